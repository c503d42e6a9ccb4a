// CpuRayCaster.cpp — the per-ray loop of the GL ray caster (Shaders.h kRaycastFragment), in C++,
// templated on sample type, interpolation and mode so that the per-sample branches fold away.
#include "voxwall/render/cpu/CpuRayCaster.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <optional>

#include "CpuRayCasterKernel.h"
#include "voxwall/core/Error.h"

namespace voxwall::render {

namespace cpu {

StepTables stepTables(const RayContext& c, const float* alpha, int stride, ThreadPool& pool,
                      std::vector<float>& storage, std::vector<uint32_t>& pairs,
                      std::array<double, 3>& key) {
    float lo = 1e30f, hi = 0;
    for (int j = 0; j <= 8; ++j)
        for (int i = 0; i <= 8; ++i) {
            const Ray r =
                makeRay(c, float(c.s.width) * float(i) / 8, float(c.s.height) * float(j) / 8);
            const float len = r.step(c);
            if (!(len > 0)) return {};  // a degenerate view: pow() per sample
            lo = std::min(lo, len);
            hi = std::max(hi, len);
        }
    // The grid is absolute (bins of exp(b * log1p(kStepRatio))), so the tiles of one wall share
    // their tables: the range held grows to cover each new tile and only missing bins are built.
    const int bLo = StepTables::binOf(double(lo) / 1.01),
              bHi = StepTables::binOf(double(hi) * 1.01);
    int newLo = bLo, newHi = bHi;
    const bool same = key[2] == c.s.opacityUnit && key[1] > 0;
    const int heldLo = int(key[0]), heldHi = int(key[0]) + int(key[1]) - 1;
    if (same) {
        newLo = std::min(newLo, heldLo);
        newHi = std::max(newHi, heldHi);
        if (newHi - newLo + 1 > kMaxStepTables) newLo = bLo, newHi = bHi;  // start over
    }
    if (newHi - newLo + 1 > kMaxStepTables) return {};
    const bool keep = same && newLo <= heldLo && newHi >= heldHi;
    if (!(keep && newLo == heldLo && newHi == heldHi)) {
        std::vector<float> grown(size_t(newHi - newLo + 1) * kLut);
        std::vector<uint32_t> grownPairs(grown.size());
        if (keep) {
            std::copy(storage.begin(), storage.end(),
                      grown.begin() + size_t(heldLo - newLo) * kLut);
            std::copy(pairs.begin(), pairs.end(),
                      grownPairs.begin() + size_t(heldLo - newLo) * kLut);
        }
        std::vector<float> log1ma(kLut);
        for (int i = 0; i < kLut; ++i)
            log1ma[size_t(i)] =
                float(std::log2(std::max(1.0 - double(alpha[size_t(i) * size_t(stride)]), 0.0)));
        pool.parallelFor(size_t(newHi - newLo + 1), [&](size_t b) {
            const int bin = newLo + int(b);
            if (keep && bin >= heldLo && bin <= heldHi) return;
            const float units =
                float(std::exp(double(bin) * std::log1p(kStepRatio)) / c.s.opacityUnit);
            float* out = &grown[b * kLut];
            for (int i = 0; i < kLut; ++i) out[i] = 1.0f - std::exp2(log1ma[size_t(i)] * units);
            packAlphaPairs(out, 1, &grownPairs[b * kLut]);  // the SIMD loop's fp16 pairs
        });
        storage = std::move(grown);
        pairs = std::move(grownPairs);
        key = {double(newLo), double(newHi - newLo + 1), c.s.opacityUnit};
    }
    StepTables t;
    t.binLo = int(key[0]);
    t.count = int(key[1]);
    t.alphas = storage.data();
    return t;
}

}  // namespace cpu

namespace {

using namespace cpu;

template <class T, bool kLinear, Mode kMode>
uint64_t drawBlock(const RayContext& c, const Texels<T>& vol, int bx, int by, FloatImage& target) {
    uint64_t samples = 0;
    const int x1 = std::min(bx + kBlock, target.width), y1 = std::min(by + kBlock, target.height);
    for (int py = by; py < y1; ++py)  // py counts from the bottom, as gl_FragCoord does
        for (int px = bx; px < x1; ++px) {
            Ray ray = makeRay(c, float(px) + 0.5f, float(py) + 0.5f);
            if (c.s.jitter)
                ray.jitter = rayJitter(px + c.s.jitterOrigin.x, py + c.s.jitterOrigin.y);
            blendOver(target, px, py, castRay<T, kLinear, kMode>(c, vol, ray, samples));
        }
    return samples;
}

}  // namespace

std::string CpuRayCaster::simdTarget() {
    return simdTargetName();
}

CpuRayCaster::CpuRayCaster(VolumeInfo volume, ThreadPool* pool)
    : mVolume(volume), mPool(pool ? pool : &ThreadPool::shared()) {
    VOXWALL_CHECK(volume.dims.x > 0 && volume.dims.y > 0 && volume.dims.z > 0);
}

void CpuRayCaster::setTransferFunction(const TransferFunction& tf) {
    static std::atomic<uint64_t> ids{0};
    mTf = tf;
    mTfId = ++ids;
    mCorrectedStep = -1;
    mStepKey = {};
}

void CpuRayCaster::render(const LevelPlacement& level, std::span<const std::byte> samples,
                          const glm::dmat4& objectToClip, const RenderParams& params,
                          FloatImage& target, CellMap* cells) {
    VOXWALL_CHECK(samples.size() == size_t(level.dims.product()) * sampleBytes(level.sampleType) *
                                        size_t(mVolume.channels));
    VOXWALL_CHECK(target.width > 0 && target.height > 0 &&
                  target.rgba.size() == size_t(target.width) * size_t(target.height) * 4);
    if (mChannels.interpretation != Interpretation::Grey)
        return renderColour(level, samples, objectToClip, params, target, cells);
    VOXWALL_CHECK(mVolume.channels == 1);
    RayContext c = contextOf(
        planSampling(mVolume, mTf, level, objectToClip, params, target.width, target.height),
        level);
    const Sampling& s = c.s;

    if (s.lutStep > 0) {
        if (s.lutStep != mCorrectedStep || params.opacityUnit != mCorrectedUnit) {
            mCorrected = correctedLut(mTf, s.lutStep, params.opacityUnit);
            mCorrectedStep = s.lutStep;
            mCorrectedUnit = params.opacityUnit;
        }
        c.lut.e = mCorrected.data();
    } else {
        c.lut.e = mTf.lut().data();
    }

    if (params.mode == Mode::Composite && s.lutStep <= 0)
        c.steps = stepTables(c, &mTf.lut()[0][3], 4, *mPool, mStepAlphas, mStepPairs, mStepKey);

    // Empty-space leaping over the level's own cells (CellMap.h).
    std::optional<CellMap> own;
    if (params.emptySpaceSkipping && params.mode != Mode::Mip) {
        VOXWALL_CHECK(!cells || cells->dims() == level.dims);
        if (!cells) cells = &own.emplace(level.dims, level.sampleType, samples, *mPool);
        c.dist = cells->distances({mTfId, params.mode, c.vScale, c.vOffset, c.isoRaw}, mTf);
        const Vec3i g = cells->grid();
        c.gridSize = glm::ivec3(int(g.x), int(g.y), int(g.z));
    }

    const std::vector<uint64_t> rgb = packRgb(c.lut.e);
    c.rgb = rgb.data();
    std::vector<uint32_t> lutPairs;
    if (params.mode == Mode::Composite) {
        if (s.lutStep > 0) {
            lutPairs.resize(kLut);
            if (c.lut.alpha)
                packAlphaPairs(c.lut.alpha, 1, lutPairs.data());
            else
                packAlphaPairs(&c.lut.e[0][3], 4, lutPairs.data());
            c.alphaPairs = lutPairs.data();
        } else if (c.steps.count > 0) {
            c.alphaPairs = mStepPairs.data();  // packed with the tables (stepTables)
        }
    }

    if (mSimd && drawBlocksSimd(*mPool, params, level, samples, target, mLastSamples,
                                [&](const SimdBlock& b) { return drawBlockSimd(c, b, target); }))
        return;
    const int bw = (target.width + kBlock - 1) / kBlock, bh = (target.height + kBlock - 1) / kBlock;
    std::atomic<uint64_t> total{0};
    auto run = [&]<class T>(const T* data) {
        const Texels<T> vol{data,
                            int(level.dims.x),
                            int(level.dims.y),
                            int(level.dims.z),
                            size_t(level.dims.x),
                            size_t(level.dims.x * level.dims.y)};
        auto draw = [&]<bool kLinear, Mode kMode>() {
            mPool->parallelFor(size_t(bw) * size_t(bh), [&](size_t i) {
                const int bx = int(i % size_t(bw)) * kBlock, by = int(i / size_t(bw)) * kBlock;
                total += drawBlock<T, kLinear, kMode>(c, vol, bx, by, target);
            });
        };
        forModes(params, draw);
    };
    forSampleType(level.sampleType, samples.data(), run);
    mLastSamples = total;
}

}  // namespace voxwall::render
