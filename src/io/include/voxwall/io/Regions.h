// voxwall/io/Regions.h — a box of a volume stored voxel by voxel (x fastest, then y, then z) as
// runs of consecutive voxels: what readRegion does for raw and uncompressed files and for memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "voxwall/core/Vec3.h"

namespace voxwall::io {

/// Whether `box` spans whole slices of a volume of `dims` (all of x and y).
constexpr bool spansSlices(const Box3i& box, Vec3i dims) {
    return box.lo.x == 0 && box.lo.y == 0 && box.hi.x == dims.x && box.hi.y == dims.y;
}

/// Calls run(at, n, out) for each run of n consecutive voxels of `box` in a volume of `dims`: the
/// run starts at voxel `at` of the volume and at voxel `out` of the box (box order). A run is a
/// row, or a whole slice's rows when box spans x and `joinRows`. InternalError unless box lies in
/// dims.
void forEachRegionRun(Vec3i dims, const Box3i& box, bool joinRows,
                      const std::function<void(uint64_t at, uint64_t n, uint64_t out)>& run);

}  // namespace voxwall::io
