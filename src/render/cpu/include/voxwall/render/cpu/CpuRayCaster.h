// voxwall/render/cpu/CpuRayCaster.h — the CPU backend: ray casting of a level volume straight from
// its uint8/uint16 samples (no float copy, no GL), on every core.
//
// It draws from the same Sampling plan as the GL backend (Sampling.h): rays through pixel
// centres, samples where the shared plane stack cuts each ray, GL's texture conventions
// (trilinear with clamp-to-edge, texel centres at (i + 0.5) / n; a 1024-entry LUT read
// linearly), the same opacity correction and early ray termination, so a tile looks the same
// whichever backend drew it. Empty space is skipped over finer cells than GL's (CellMap.h): a
// skipped sample is one that could not be visible, so the picture does not change. The image is
// split into 16 x 16 pixel blocks shared out over a thread pool; each block composites over what
// the target holds, like GL's (ONE, ONE_MINUS_SRC_ALPHA) blend.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/core/ThreadPool.h"
#include "voxwall/render/Channels.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/cpu/CellMap.h"

namespace voxwall::render {

class CpuRayCaster {
  public:
    /// pool: the threads to draw with (nullptr: ThreadPool::shared(), one per core).
    explicit CpuRayCaster(VolumeInfo volume, ThreadPool* pool = nullptr);

    const VolumeInfo& volume() const { return mVolume; }
    void setTransferFunction(const TransferFunction& tf);
    const TransferFunction& transferFunction() const { return mTf; }

    /// How the channels of a colour / multi-channel volume are shown (Channels.h); Grey by
    /// default. Not validated here (TileBackend::setChannels does): it must match
    /// volume().channels. Rgb, Rgba and Multichannel go through the Highway colour loop
    /// (CpuRayCasterSimdColour.cpp; the scalar loop of CpuRayCasterColour.cpp where simd() is
    /// off or sampling is nearest) and leap empty space as grey volumes do, their cells
    /// classified by these settings: hiding a channel takes its samples out of the frame.
    void setChannels(const ChannelSettings& settings) { mChannels = settings; }
    const ChannelSettings& channels() const { return mChannels; }

    /// Draws the level volume `samples` (x fastest, level.dims voxels of level.sampleType, each
    /// volume().channels interleaved samples) seen through objectToClip, over target
    /// (premultiplied RGBA, rows top-down; its size is the viewport). Method::Slice is drawn by
    /// ray casting: it samples the same planes. Empty space (params.emptySpaceSkipping,
    /// composite and iso; the scalar colour loop does not) is leapt over with `cells`, the
    /// CellMap of these samples (with volume().channels channels),
    /// which keeps its distances per transfer function; without one, render() makes one for
    /// this call (a pass over the samples).
    void render(const LevelPlacement& level, std::span<const std::byte> samples,
                const glm::dmat4& objectToClip, const RenderParams& params, FloatImage& target,
                CellMap* cells = nullptr);

    /// Trilinear rays go through the Highway loop (CpuRayCasterSimd.cpp: samples N at a time,
    /// N the lanes of the widest SIMD target this CPU has) unless set off: then, and for nearest
    /// sampling, through the scalar loop. The two agree within float rounding.
    void setSimd(bool on) { mSimd = on; }
    bool simd() const { return mSimd; }
    /// The SIMD target the Highway loop runs on here (Highway's name: "AVX2", "AVX3", ...).
    static std::string simdTarget();

    /// Samples taken in the last render() (for samples-per-second figures).
    uint64_t lastSampleCount() const { return mLastSamples; }

  private:
    /// render() for Rgb, Rgba and Multichannel (CpuRayCasterColour.cpp).
    void renderColour(const LevelPlacement& level, std::span<const std::byte> samples,
                      const glm::dmat4& objectToClip, const RenderParams& params,
                      FloatImage& target, CellMap* cells);

    VolumeInfo mVolume;
    ChannelSettings mChannels;
    TransferFunction mTf;
    ThreadPool* mPool;
    uint64_t mTfId = 0;  ///< names mTf's content for CellMap's cache (unique in the process)
    std::vector<std::array<float, 4>> mCorrected;  ///< LUT corrected for mCorrectedStep
    double mCorrectedStep = -1, mCorrectedUnit = -1;
    std::vector<float> mStepAlphas;    ///< perspective: alpha tables per step (CpuRayCaster.cpp)
    std::array<double, 3> mStepKey{};  ///< first bin, count, opacity unit of mStepAlphas
    std::vector<uint32_t> mStepPairs;  ///< mStepAlphas as fp16 pairs (the SIMD loop's)
    /// Rgba in perspective: the same per step for the windowed A (alpha a over one unit at a)
    std::vector<float> mAStepAlphas;
    std::array<double, 3> mAStepKey{};
    std::vector<uint32_t> mAStepPairs;
    uint64_t mLastSamples = 0;
    bool mSimd = true;
};

}  // namespace voxwall::render
