// voxwall/test/BoxMean.h — how far a coarse level is from the box filter of level 0: the check
// of the integer Haar pyramid's levels, on its own and in a store (test support, header-only).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "voxwall/core/Vec3.h"

namespace voxwall::test {

struct LevelError {
    double max = 0;   ///< largest |error|
    double bias = 0;  ///< the mean signed error
};

/// Over every voxel (x, y, z) of a level of blocks of s^3 level-0 voxels (`coarse` voxels),
/// got(x, y, z) against the mean of its block's level0(x, y, z) of a level 0 of `dims`, the edge
/// voxel repeated beyond it (the store's partial blocks).
template <class Level0, class Got>
LevelError boxMeanError(Vec3i dims, int64_t s, Vec3i coarse, const Level0& level0, const Got& got) {
    double sumErr = 0, maxErr = 0;
    for (int64_t z = 0; z < coarse.z; ++z)
        for (int64_t y = 0; y < coarse.y; ++y)
            for (int64_t x = 0; x < coarse.x; ++x) {
                double sum = 0;
                for (int64_t cz = 0; cz < s; ++cz)
                    for (int64_t cy = 0; cy < s; ++cy)
                        for (int64_t cx = 0; cx < s; ++cx)
                            sum += level0(std::min(x * s + cx, dims.x - 1),
                                          std::min(y * s + cy, dims.y - 1),
                                          std::min(z * s + cz, dims.z - 1));
                const double err = got(x, y, z) - sum / double(s * s * s);
                sumErr += err;
                maxErr = std::max(maxErr, std::abs(err));
            }
    return {maxErr, sumErr / double(coarse.product())};
}

}  // namespace voxwall::test
