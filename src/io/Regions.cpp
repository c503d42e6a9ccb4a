// Regions.cpp — the runs of a box in a volume stored row by row.
#include "voxwall/io/Regions.h"

#include "voxwall/core/Error.h"

namespace voxwall::io {

void forEachRegionRun(Vec3i dims, const Box3i& box, bool joinRows,
                      const std::function<void(uint64_t at, uint64_t n, uint64_t out)>& run) {
    VOXWALL_CHECK((!box.empty() && Box3i{{0, 0, 0}, dims}.contains(box)));
    const Vec3i n = box.size();
    const uint64_t sx = uint64_t(dims.x), sxy = sx * uint64_t(dims.y);
    const bool whole = joinRows && box.lo.x == 0 && box.hi.x == dims.x;
    uint64_t out = 0;
    for (int64_t z = box.lo.z; z < box.hi.z; ++z) {
        const uint64_t slice = uint64_t(z) * sxy;
        if (whole) {
            const uint64_t len = uint64_t(n.y) * sx;
            run(slice + uint64_t(box.lo.y) * sx, len, out);
            out += len;
            continue;
        }
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            run(slice + uint64_t(y) * sx + uint64_t(box.lo.x), uint64_t(n.x), out);
            out += uint64_t(n.x);
        }
    }
}

}  // namespace voxwall::io
