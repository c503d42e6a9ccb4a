// CpuBackend.cpp — the CPU TileBackend (CpuBackend.h).
#include "voxwall/render/cpu/CpuBackend.h"

#include <climits>
#include <optional>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/render/TilePicture.h"
#include "voxwall/render/cpu/CellMap.h"
#include "voxwall/render/cpu/CpuRayCaster.h"

namespace voxwall::render {

namespace {

class CpuVolume final : public TileVolume {
  public:
    CpuVolume(LevelData d, Vec3i volumeDims)
        : TileVolume(d.level, d.box, d.sampleType, d.channels),
          placement(placeLevel(d.sampleType, d.level, d.box, volumeDims)),
          samples(std::move(d.samples)) {
        if (channels() <= CellMap::kMaxChannels)
            cells =
                CellMap(placement.dims, d.sampleType, samples, ThreadPool::shared(), channels());
    }
    LevelPlacement placement;
    std::vector<std::byte> samples;
    /// The samples' own empty-space cells; their distances are cached per TF (per channel
    /// settings for colour and multichannel volumes).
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

std::unique_ptr<TileBackend> makeCpuBackend(const VolumeInfo& volume) {
    return std::make_unique<CpuBackend>(volume);
}

}  // namespace voxwall::render
