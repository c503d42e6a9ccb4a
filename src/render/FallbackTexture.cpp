// FallbackTexture.cpp — the resident whole-volume texture and the tolerant level loader.
#include "voxwall/render/FallbackTexture.h"

#include <epoxy/gl.h>

#include <cstring>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render {

namespace {

/// 2x2x2 box filter of a level-k volume into level k+1 (the store's level rule: ceil dims).
store::LevelVolume halve(const store::LevelVolume& v) {
    store::LevelVolume out;
    out.level = v.level + 1;
    out.sampleType = v.sampleType;
    out.box = {{v.box.lo.x / 2, v.box.lo.y / 2, v.box.lo.z / 2}, ceilDiv(v.box.hi, 2)};
    const Vec3i d = v.box.size(), o = out.box.size();
    const size_t bps = sampleBytes(v.sampleType);
    out.data.resize(size_t(o.product()) * bps);
    auto get = [&](int64_t x, int64_t y, int64_t z) -> uint32_t {
        x = std::clamp<int64_t>(x - v.box.lo.x, 0, d.x - 1);
        y = std::clamp<int64_t>(y - v.box.lo.y, 0, d.y - 1);
        z = std::clamp<int64_t>(z - v.box.lo.z, 0, d.z - 1);
        const size_t i = size_t((z * d.y + y) * d.x + x);
        if (bps == 1) return uint32_t(v.data[i]);
        uint16_t s;
        std::memcpy(&s, &v.data[i * 2], 2);
        return s;
    };
    for (int64_t z = 0; z < o.z; ++z)
        for (int64_t y = 0; y < o.y; ++y)
            for (int64_t x = 0; x < o.x; ++x) {
                const int64_t gx = (out.box.lo.x + x) * 2, gy = (out.box.lo.y + y) * 2,
                              gz = (out.box.lo.z + z) * 2;
                uint32_t sum = 0;
                for (int c = 0; c < 8; ++c)
                    sum += get(gx + (c & 1), gy + ((c >> 1) & 1), gz + (c >> 2));
                const uint32_t mean = (sum + 4) / 8;
                const size_t i = size_t((z * o.y + y) * o.x + x);
                if (bps == 1) {
                    out.data[i] = std::byte(mean);
                } else {
                    const uint16_t s = uint16_t(mean);
                    std::memcpy(&out.data[i * 2], &s, 2);
                }
            }
    return out;
}

}  // namespace

store::LevelVolume readLevelOrCoarser(const store::VolumeStore& store, int level, const Box3i& box0,
                                      std::vector<std::string>& warnings, double* loadMs,
                                      unsigned threads) {
    const int levels = store.manifest().levels;
    const Stopwatch watch;
    for (int k = level;; ++k) {
        try {
            auto v = store.readBox(k, box0, nullptr, threads);
            if (loadMs) *loadMs = watch.ms();
            return v;
        } catch (const FormatError& e) {
            if (k >= levels) throw;
            std::string w =
                fmt::format("level {} unreadable ({}); trying level {}", k, e.what(), k + 1);
            warnings.push_back(std::move(w));
        }
    }
}

VolumeTexture uploadOrCoarser(store::LevelVolume v, Vec3i volumeDims,
                              std::vector<std::string>& warnings, double* uploadMs) {
    const int limit = VolumeTexture::maxSize();
    const Vec3i d = v.box.size();
    if (d.x > limit || d.y > limit || d.z > limit) {
        std::string w =
            fmt::format("a {} texture exceeds GL_MAX_3D_TEXTURE_SIZE {}; using level {}",
                        toString(d), limit, v.level + 1);
        warnings.push_back(std::move(w));
        return uploadOrCoarser(halve(v), volumeDims, warnings, uploadMs);
    }
    const Stopwatch watch;
    VolumeTexture tex(v, volumeDims);
    glFinish();  // the upload time includes the driver's copy, not only the call
    if (uploadMs) *uploadMs = watch.ms();
    return tex;
}

int FallbackTexture::levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget) {
    const uint64_t byByte = byteBudget / sampleBytes(m.sampleType);
    return view::levelForBudget(m.dims, std::min(voxelBudget, byByte), m.levels);
}

FallbackTexture::FallbackTexture(const store::VolumeStore& store, uint64_t voxelBudget,
                                 uint64_t byteBudget)
    : mTexture(uploadOrCoarser(
          readLevelOrCoarser(store, levelFor(store.manifest(), voxelBudget, byteBudget),
                             store.manifest().volumeBox(), mWarnings, &mTimes.loadMs),
          store.manifest().dims, mWarnings, &mTimes.uploadMs)) {}

}  // namespace voxwall::render
