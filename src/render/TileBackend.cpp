// TileBackend.cpp — the GL and CPU backends and the auto choice between them.
#include "voxwall/render/TileBackend.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/render/CpuRayCaster.h"
#include "voxwall/render/EglContext.h"
#include "voxwall/render/Framebuffer.h"
#include "voxwall/render/VolumeRenderer.h"
#include "voxwall/render/VolumeTexture.h"

namespace voxwall::render {

std::string_view rendererName(Renderer r) {
    constexpr std::string_view names[] = {"auto", "cpu", "gl"};  // the enum's order
    return names[size_t(r)];
}

bool isSoftwareGl(std::string_view description) {
    std::string s(description);
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* name : {"llvmpipe", "softpipe", "swrast"})
        if (s.find(name) != std::string::npos) return true;
    return false;
}

namespace {

class GlVolume final : public TileVolume {
  public:
    GlVolume(const LevelData& d, Vec3i volumeDims)
        : TileVolume(d.level, d.box, d.sampleType, d.channels),
          texture(d.sampleType, d.level, d.box, volumeDims, d.samples, d.channels) {}
    VolumeTexture texture;
};

/// settings, checked against a volume of `count` channels (Channels.h): the interpretation's
/// channel count, 1 to kMaxDrawnChannels channels, a colour window lo < hi.
ChannelSettings checkedChannels(const ChannelSettings& settings, int count) {
    const int expected = settings.interpretation == Interpretation::Grey  ? 1
                         : settings.interpretation == Interpretation::Rgb ? 3
                         : settings.interpretation == Interpretation::Rgba
                             ? 4
                             : int(settings.channels.size());
    if (expected != count)
        throw ValueError(fmt::format("{} channel settings for a volume of {} channel(s)",
                                     interpretationName(settings.interpretation), count));
    if (count < 1 || count > kMaxDrawnChannels)
        throw ValueError(
            fmt::format("{} channels: at most {} are drawn", count, kMaxDrawnChannels));
    const auto& w = settings.window;
    if (!(std::isfinite(w[0]) && std::isfinite(w[1]) && w[0] < w[1]))
        throw ValueError(
            fmt::format("colour window [{}, {}]: needs lo < hi (stored values)", w[0], w[1]));
    for (const auto& ch : settings.channels)
        if (const auto& cw = ch.tf.window(); cw && !((*cw)[0] < (*cw)[1]))
            throw ValueError(fmt::format("channel {}: window [{}, {}] needs lo < hi", ch.name,
                                         (*cw)[0], (*cw)[1]));
    return settings;
}

class GlBackend final : public TileBackend {
  public:
    GlBackend(std::unique_ptr<EglContext> context, const VolumeInfo& volume)
        : mContext(std::move(context)),
          mVolumeDims(volume.dims),
          mChannelCount(volume.channels),
          mRenderer(volume) {}
    ~GlBackend() override {
        // The textures and framebuffers go in this context (a window's may have been current).
        mContext->makeCurrent();
    }

    Renderer kind() const override { return Renderer::Gl; }
    std::string description() const override { return mContext->description(); }
    void makeCurrent() override { mContext->makeCurrent(); }
    void setTransferFunction(const TransferFunction& tf) override {
        mRenderer.setTransferFunction(tf);
    }
    const TransferFunction& transferFunction() const override {
        return mRenderer.transferFunction();
    }
    std::array<double, 2> window() const override { return mRenderer.window(); }
    void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map) override {
        mRenderer.setEmptySpaceMap(std::move(map));
    }
    void setChannels(const ChannelSettings& settings) override {
        mChannels = checkedChannels(settings, mChannelCount);
        mRenderer.setChannels(mChannels);
    }
    const ChannelSettings& channels() const override { return mChannels; }
    int maxVolumeEdge() const override { return VolumeTexture::maxSize(); }
    std::unique_ptr<TileVolume> upload(LevelData data, double* uploadMs) override {
        VOXWALL_CHECK(data.channels == mChannelCount);
        const Stopwatch watch;
        auto v = std::make_unique<GlVolume>(data, mVolumeDims);
        glFinish();  // the upload time includes the driver's copy, not only the call
        if (uploadMs) *uploadMs = watch.ms();
        return v;
    }
    void begin(int width, int height) override {
        if (!mTarget || mTarget->width() != width || mTarget->height() != height)
            mTarget = std::make_unique<Framebuffer>(width, height);
        mTarget->clear();
    }
    void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
              const RenderParams& params) override {
        VOXWALL_CHECK(mTarget);
        mRenderer.render(static_cast<const GlVolume&>(volume).texture, objectToClip, params,
                         *mTarget);
        glFinish();
    }
    FloatImage read() override {
        VOXWALL_CHECK(mTarget);
        return mTarget->read();
    }

  private:
    std::unique_ptr<EglContext> mContext;  // before everything that needs GL, destroyed after
    Vec3i mVolumeDims;
    int mChannelCount;
    ChannelSettings mChannels;
    VolumeRenderer mRenderer;
    std::unique_ptr<Framebuffer> mTarget;
};

class CpuVolume final : public TileVolume {
  public:
    CpuVolume(LevelData d, Vec3i volumeDims)
        : TileVolume(d.level, d.box, d.sampleType, d.channels),
          placement(placeLevel(d.sampleType, d.level, d.box, volumeDims)),
          samples(std::move(d.samples)) {}
    LevelPlacement placement;
    std::vector<std::byte> samples;
};

class CpuBackend final : public TileBackend {
  public:
    explicit CpuBackend(const VolumeInfo& volume)
        : mVolume(volume), mCaster(volume, &ThreadPool::shared()) {}

    Renderer kind() const override { return Renderer::Cpu; }
    std::string description() const override {
        return fmt::format("CPU ray caster, {} threads", ThreadPool::shared().size());
    }
    void makeCurrent() override {}
    void setTransferFunction(const TransferFunction& tf) override {
        mCaster.setTransferFunction(tf);
    }
    const TransferFunction& transferFunction() const override { return mCaster.transferFunction(); }
    std::array<double, 2> window() const override {
        return windowOf(mVolume, mCaster.transferFunction());
    }
    void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map) override {
        mCaster.setEmptySpaceMap(std::move(map));
    }
    void setChannels(const ChannelSettings& settings) override {
        mChannels = checkedChannels(settings, mVolume.channels);
        mCaster.setChannels(mChannels);
    }
    const ChannelSettings& channels() const override { return mChannels; }
    int maxVolumeEdge() const override { return INT_MAX; }
    std::unique_ptr<TileVolume> upload(LevelData data, double* uploadMs) override {
        VOXWALL_CHECK(!data.box.empty() && data.level >= 0);
        VOXWALL_CHECK(data.channels == mVolume.channels);
        VOXWALL_CHECK(data.samples.size() == uint64_t(data.box.volume()) *
                                                 sampleBytes(data.sampleType) *
                                                 uint64_t(data.channels));
        if (uploadMs) *uploadMs = 0;  // the samples are drawn where they are
        return std::make_unique<CpuVolume>(std::move(data), mVolume.dims);
    }
    void begin(int width, int height) override {
        VOXWALL_CHECK(width > 0 && height > 0);
        mTarget.width = width;
        mTarget.height = height;
        mTarget.rgba.assign(size_t(width) * size_t(height) * 4, 0.0f);
    }
    void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
              const RenderParams& params) override {
        const auto& v = static_cast<const CpuVolume&>(volume);
        mCaster.render(v.placement, v.samples, objectToClip, params, mTarget);
    }
    FloatImage read() override { return mTarget; }

  private:
    VolumeInfo mVolume;
    CpuRayCaster mCaster;
    ChannelSettings mChannels;
    FloatImage mTarget;
};

}  // namespace

std::unique_ptr<TileBackend> makeTileBackend(Renderer renderer, const VolumeInfo& volume,
                                             GlPlatform platform) {
    if (renderer == Renderer::Cpu) return std::make_unique<CpuBackend>(volume);
    std::unique_ptr<EglContext> context;
    try {
        context = std::make_unique<EglContext>(platform);
    } catch (const RuntimeError& e) {
        if (renderer == Renderer::Gl) throw;
        spdlog::info("renderer auto: no GL context ({}); drawing on the CPU", e.what());
        return std::make_unique<CpuBackend>(volume);
    }
    if (renderer == Renderer::Auto && isSoftwareGl(context->description())) {
        spdlog::info("renderer auto: {} is a software rasterizer; drawing on the CPU",
                     context->description());
        context.reset();
        return std::make_unique<CpuBackend>(volume);
    }
    return std::make_unique<GlBackend>(std::move(context), volume);
}

}  // namespace voxwall::render
