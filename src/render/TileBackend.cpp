// TileBackend.cpp — the GL and CPU backends and the auto choice between them.
#include "voxwall/render/TileBackend.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "PictureDrawer.h"

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/render/CpuRayCaster.h"
#include "voxwall/render/EglContext.h"
#include "voxwall/render/Framebuffer.h"
#include "voxwall/render/GlfwWindow.h"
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

/// A C > 1 volume is drawn only under settings for C channels (never as grey: that would show
/// channel 0 alone, or read past it).
void checkDrawable(const TileVolume& volume, const ChannelSettings& settings) {
    if (volume.channels() > 1 && settings.interpretation == Interpretation::Grey)
        throw ValueError(fmt::format(
            "a {}-channel volume is drawn as rgb, rgba or multichannel (setChannels), not grey",
            volume.channels()));
}

/// What reads a GL backend's pictures back: in its context, into an RGBA8 target of the size
/// asked (only that many pixels leave the GPU).
struct GlReader {
    GlContext* context = nullptr;  ///< the backend's
    bool sharedWithWindows = false;
    std::optional<PictureDrawer> drawer;
    gl::Texture texture;
    gl::Framebuffer fbo;
    int width = 0, height = 0;

    Image read(const Framebuffer& src, std::array<float, 3> background, int w, int h) {
        VOXWALL_CHECK(w > 0 && h > 0);
        context->makeCurrent();
        if (!drawer) drawer.emplace();
        if (!fbo) {
            GLuint id = 0;
            glCreateFramebuffers(1, &id);
            fbo = gl::Framebuffer(id);
        }
        if (w != width || h != height) {
            texture = gl::createTexture(GL_TEXTURE_2D);
            glTextureStorage2D(texture.get(), 1, GL_RGBA8, w, h);
            glNamedFramebufferTexture(fbo.get(), GL_COLOR_ATTACHMENT0, texture.get(), 0);
            width = w;
            height = h;
        }
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo.get());
        // The target's row 0 is the picture's top row: the pixels come back as an Image's.
        drawer->draw(src.colorTexture(), src.width(), src.height(), background, w, h, true);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
        Image out(w, h);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glGetTextureImage(texture.get(), 0, GL_RGBA, GL_UNSIGNED_BYTE, GLsizei(out.rgba.size()),
                          out.rgba.data());
        gl::check("reading a tile picture back");
        countReadback(out.rgba.size());
        return out;
    }
};

class GlPicture final : public GlTilePicture {
  public:
    GlPicture(std::shared_ptr<const Framebuffer> target, GlReader* reader)
        : GlTilePicture(target->width(), target->height()),
          mTarget(std::move(target)),
          mReader(reader) {}
    FloatImage read() const override {
        mReader->context->makeCurrent();
        return mTarget->read();
    }
    Image image(std::array<float, 3> background, int w, int h) const override {
        // A wall at rest sends the same picture every frame: read it once.
        if (!mLast || mLastBackground != background || mLast->width != w || mLast->height != h) {
            mLast = mReader->read(*mTarget, background, w, h);
            mLastBackground = background;
        }
        return *mLast;
    }
    GLuint texture() const override { return mTarget->colorTexture(); }
    bool sharedWithWindows() const override { return mReader->sharedWithWindows; }

  private:
    std::shared_ptr<const Framebuffer> mTarget;
    GlReader* mReader;
    mutable std::optional<Image> mLast;
    mutable std::array<float, 3> mLastBackground{};
};

/// Targets that pictures may still hold: begin() takes one nobody holds (use_count 1), so a
/// picture is never drawn over, and frees the free ones of other sizes.
template <class Target, class Make>
std::shared_ptr<Target> takeTarget(std::vector<std::shared_ptr<Target>>& pool, int w, int h,
                                   Make make) {
    std::erase_if(pool, [&](const auto& t) {
        return t.use_count() == 1 && (t->width != w || t->height != h);
    });
    for (auto& t : pool)
        if (t.use_count() == 1) return t;
    pool.push_back(make());
    return pool.back();
}

class GlBackend final : public TileBackend {
  public:
    GlBackend(std::unique_ptr<GlContext> context, bool sharedWithWindows, const VolumeInfo& volume)
        : mContext(std::move(context)),
          mVolumeDims(volume.dims),
          mChannelCount(volume.channels),
          mRenderer(volume),
          mReader(std::make_unique<GlReader>()) {
        mReader->context = mContext.get();
        mReader->sharedWithWindows = sharedWithWindows;
    }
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
        mTarget.reset();
        mTarget = takeTarget(mTargets, width, height,
                             [&] { return std::make_shared<SizedFramebuffer>(width, height); });
        mTarget->fb.clear();
    }
    void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
              const RenderParams& params) override {
        VOXWALL_CHECK(mTarget);
        checkDrawable(volume, mChannels);
        mRenderer.render(static_cast<const GlVolume&>(volume).texture, objectToClip, params,
                         mTarget->fb);
        glFinish();  // also what lets a window's context (or a reader) use the target now
    }
    FloatImage read() override {
        VOXWALL_CHECK(mTarget);
        return mTarget->fb.read();
    }
    std::shared_ptr<const TilePicture> picture() override {
        VOXWALL_CHECK(mTarget);
        // The picture holds the target (aliasing the pool's entry) until it is dropped.
        return std::make_shared<GlPicture>(
            std::shared_ptr<const Framebuffer>(mTarget, &mTarget->fb), mReader.get());
    }

  private:
    struct SizedFramebuffer {
        SizedFramebuffer(int w, int h) : width(w), height(h), fb(w, h) {}
        int width, height;
        Framebuffer fb;
    };
    std::unique_ptr<GlContext> mContext;  // before everything that needs GL, destroyed after
    Vec3i mVolumeDims;
    int mChannelCount;
    ChannelSettings mChannels;
    VolumeRenderer mRenderer;
    std::unique_ptr<GlReader> mReader;  // pictures point at it
    std::vector<std::shared_ptr<SizedFramebuffer>> mTargets;
    std::shared_ptr<SizedFramebuffer> mTarget;
};

class CpuVolume final : public TileVolume {
  public:
    CpuVolume(LevelData d, Vec3i volumeDims)
        : TileVolume(d.level, d.box, d.sampleType, d.channels),
          placement(placeLevel(d.sampleType, d.level, d.box, volumeDims)),
          samples(std::move(d.samples)) {
        if (channels() == 1)
            cells = CellMap(placement.dims, d.sampleType, samples, ThreadPool::shared());
    }
    LevelPlacement placement;
    std::vector<std::byte> samples;
    /// The samples' own empty-space cells (grey volumes); their distances are cached per TF.
    mutable CellMap cells;
};

/// The CPU's pixels are where they are: an image is made once per background (a node's windows
/// upload it once per frame; the front-end's copy is downscaled from it).
class CpuPicture final : public CpuTilePicture {
  public:
    explicit CpuPicture(std::shared_ptr<const FloatImage> target)
        : CpuTilePicture(target->width, target->height), mTarget(std::move(target)) {}
    FloatImage read() const override { return *mTarget; }
    const Image& composited(std::array<float, 3> background) const override {
        if (!mImage || mBackground != background) {
            mImage = mTarget->toImage(background);
            mBackground = background;
        }
        return *mImage;
    }
    Image image(std::array<float, 3> background, int w, int h) const override {
        const Image& full = composited(background);
        return w == width() && h == height() ? full : full.resized(w, h);
    }

  private:
    std::shared_ptr<const FloatImage> mTarget;
    mutable std::optional<Image> mImage;
    mutable std::array<float, 3> mBackground{};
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
    /// The CPU ray caster leaps over each volume's own finer cells (CellMap, made at upload):
    /// the store's brick map is not needed.
    void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap>) override {}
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
        mTarget.reset();
        mTarget = takeTarget(mTargets, width, height, [&] {
            auto t = std::make_shared<FloatImage>();
            t->width = width;
            t->height = height;
            return t;
        });
        mTarget->rgba.assign(size_t(width) * size_t(height) * 4, 0.0f);
    }
    void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
              const RenderParams& params) override {
        const auto& v = static_cast<const CpuVolume&>(volume);
        checkDrawable(volume, mChannels);
        VOXWALL_CHECK(mTarget);
        mCaster.render(v.placement, v.samples, objectToClip, params, *mTarget,
                       v.cells.empty() ? nullptr : &v.cells);
    }
    FloatImage read() override {
        VOXWALL_CHECK(mTarget);
        return *mTarget;
    }
    std::shared_ptr<const TilePicture> picture() override {
        VOXWALL_CHECK(mTarget);
        return std::make_shared<CpuPicture>(mTarget);
    }

  private:
    VolumeInfo mVolume;
    CpuRayCaster mCaster;
    ChannelSettings mChannels;
    std::vector<std::shared_ptr<FloatImage>> mTargets;  // see takeTarget
    std::shared_ptr<FloatImage> mTarget;
};

}  // namespace

std::unique_ptr<TileBackend> makeTileBackend(Renderer renderer, const VolumeInfo& volume,
                                             GlPlatform platform, bool windows) {
    if (renderer == Renderer::Cpu) return std::make_unique<CpuBackend>(volume);
    std::unique_ptr<GlContext> context;
    bool shared = false;
    if (windows) {
        // The node's tile windows share this hidden window's objects: they draw its pictures
        // straight from their textures.
        try {
            WindowPlacement hidden;
            hidden.visible = false;
            hidden.share = true;
            context = std::make_unique<GlfwWindow>(16, 16, "voxwall: node context", hidden);
            shared = true;
        } catch (const RuntimeError& e) {
            spdlog::warn(
                "no window context to share with the tile windows ({}); drawing "
                "headless and reading each picture back",
                e.what());
        }
    }
    try {
        if (!context) context = std::make_unique<EglContext>(platform);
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
    return std::make_unique<GlBackend>(std::move(context), shared, volume);
}

}  // namespace voxwall::render
