#include "voxwall/wavelet/HaarPyramid.h"

#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall::wavelet {
namespace {

// Lifting of two rows element-wise: a from rowA, b from rowB, offset c = (x + parity) & 1.
inline void liftRows(const int32_t* __restrict a, const int32_t* __restrict b, int32_t* __restrict lo,
                     int32_t* __restrict hi, int64_t n, int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const int32_t c = int32_t((x + parity) & 1);
        lo[x] = (a[x] + b[x] + c) >> 1;
        hi[x] = a[x] - b[x];
    }
}

inline void unliftRows(const int32_t* __restrict lo, const int32_t* __restrict hi, int32_t* __restrict a,
                       int32_t* __restrict b, int64_t n, int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const int32_t c = int32_t((x + parity) & 1);
        const int32_t h = hi[x];
        const int32_t s = 2 * lo[x] + ((h + c) & 1) - c;  // a + b
        a[x] = (s + h) >> 1;
        b[x] = (s - h) >> 1;
    }
}

// One forward step on block `in` of dims d (all even) into `out` (same dims), octant layout:
// after it, out holds [L|H] halves along every axis.
void forwardStep(const int32_t* in, int32_t* out, int32_t* tmp, Vec3i d) {
    const int64_t nx = d.x, ny = d.y, nz = d.z, hx = nx / 2, hy = ny / 2, hz = nz / 2;
    // x: deinterleave pairs within each row, in -> tmp.
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t y = 0; y < ny; ++y) {
            const int32_t* row = in + (z * ny + y) * nx;
            int32_t* lo = tmp + (z * ny + y) * nx;
            int32_t* hi = lo + hx;
            const int parity = int((y + z) & 1);
            for (int64_t i = 0; i < hx; ++i) {
                const int32_t a = row[2 * i], b = row[2 * i + 1];
                const int32_t c = int32_t((i + parity) & 1);
                lo[i] = (a + b + c) >> 1;
                hi[i] = a - b;
            }
        }
    }
    // y: pairs of rows, tmp -> out.
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t j = 0; j < hy; ++j) {
            const int32_t* a = tmp + (z * ny + 2 * j) * nx;
            liftRows(a, a + nx, out + (z * ny + j) * nx, out + (z * ny + hy + j) * nx, nx, int((j + z) & 1));
        }
    }
    // z: pairs of planes, out -> tmp, then copy back so the result is in `out`.
    const int64_t plane = nx * ny;
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t y = 0; y < ny; ++y) {
            const int32_t* a = out + (2 * k * ny + y) * nx;
            liftRows(a, a + plane, tmp + (k * ny + y) * nx, tmp + ((hz + k) * ny + y) * nx, nx,
                     int((y + k) & 1));
        }
    }
    std::memcpy(out, tmp, size_t(d.product()) * sizeof(int32_t));
}

void inverseStepInPlace(int32_t* buf, int32_t* tmp, Vec3i d) {
    const int64_t nx = d.x, ny = d.y, nz = d.z, hx = nx / 2, hy = ny / 2, hz = nz / 2;
    const int64_t plane = nx * ny;
    // z
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t y = 0; y < ny; ++y) {
            int32_t* a = tmp + (2 * k * ny + y) * nx;
            unliftRows(buf + (k * ny + y) * nx, buf + ((hz + k) * ny + y) * nx, a, a + plane, nx,
                       int((y + k) & 1));
        }
    }
    // y
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t j = 0; j < hy; ++j) {
            int32_t* a = buf + (z * ny + 2 * j) * nx;
            unliftRows(tmp + (z * ny + j) * nx, tmp + (z * ny + hy + j) * nx, a, a + nx, nx,
                       int((j + z) & 1));
        }
    }
    // x
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t y = 0; y < ny; ++y) {
            const int32_t* lo = buf + (z * ny + y) * nx;
            const int32_t* hi = lo + hx;
            int32_t* row = tmp + (z * ny + y) * nx;
            const int parity = int((y + z) & 1);
            for (int64_t i = 0; i < hx; ++i) {
                const int32_t c = int32_t((i + parity) & 1);
                const int32_t h = hi[i];
                const int32_t s = 2 * lo[i] + ((h + c) & 1) - c;
                row[2 * i] = (s + h) >> 1;
                row[2 * i + 1] = (s - h) >> 1;
            }
        }
    }
    std::memcpy(buf, tmp, size_t(d.product()) * sizeof(int32_t));
}

// Octant o (bit 0 = x, bit 1 = y, bit 2 = z high half) of a block of dims d, as a compact array.
struct Octant {
    Vec3i h;
    int64_t ox, oy, oz;
    Octant(Vec3i d, int o)
        : h{d.x / 2, d.y / 2, d.z / 2},
          ox((o & 1) ? d.x / 2 : 0),
          oy((o & 2) ? d.y / 2 : 0),
          oz((o & 4) ? d.z / 2 : 0) {}
    int64_t blockOffset(Vec3i d, int64_t y, int64_t z) const { return ((z + oz) * d.y + (y + oy)) * d.x + ox; }
    int64_t compactOffset(int64_t y, int64_t z) const { return (z * h.y + y) * h.x; }
};

void extractOctant(const int32_t* block, int32_t* compact, Vec3i d, int o) {
    const Octant q(d, o);
    for (int64_t z = 0; z < q.h.z; ++z)
        for (int64_t y = 0; y < q.h.y; ++y)
            std::memcpy(compact + q.compactOffset(y, z), block + q.blockOffset(d, y, z), size_t(q.h.x) * 4);
}

void insertOctant(int32_t* block, const int32_t* compact, Vec3i d, int o) {
    const Octant q(d, o);
    for (int64_t z = 0; z < q.h.z; ++z)
        for (int64_t y = 0; y < q.h.y; ++y)
            std::memcpy(block + q.blockOffset(d, y, z), compact + q.compactOffset(y, z), size_t(q.h.x) * 4);
}

}  // namespace

size_t HaarPyramid::bandSize(Vec3i dims, int levels, int band) {
    if (band == 0) return size_t(ceilDiv(dims, int64_t{1} << levels).product());
    const int finerLevel = levels - band;  // this band refines to finerLevel
    return 7 * size_t(ceilDiv(dims, int64_t{1} << (finerLevel + 1)).product());
}

std::vector<std::vector<int32_t>> HaarPyramid::forward(std::vector<int32_t>& data, Vec3i dims, int levels) {
    const int64_t m = int64_t{1} << levels;
    VOXWALL_CHECK(dims.x % m == 0 && dims.y % m == 0 && dims.z % m == 0);
    VOXWALL_CHECK(data.size() == size_t(dims.product()));
    std::vector<std::vector<int32_t>> bands(size_t(levels) + 1);
    // Scratch reused across bricks on this thread: fresh zeroed pages per brick cost more than
    // the transform itself.
    thread_local std::vector<int32_t> block, tmp;
    if (block.size() < data.size()) {
        block.resize(data.size());
        tmp.resize(data.size());
    }
    Vec3i d = dims;
    int32_t* cur = data.data();
    for (int s = 0; s < levels; ++s) {
        forwardStep(cur, block.data(), tmp.data(), d);
        const Vec3i h{d.x / 2, d.y / 2, d.z / 2};
        const size_t oct = size_t(h.product());
        auto& detail = bands[size_t(levels - s)];
        detail.resize(7 * oct);
        for (int o = 1; o < 8; ++o) extractOctant(block.data(), detail.data() + size_t(o - 1) * oct, d, o);
        extractOctant(block.data(), cur, d, 0);  // the low-low-low octant is the next block
        d = h;
    }
    bands[0].assign(cur, cur + d.product());
    return bands;
}

void HaarPyramid::inverseStep(std::span<const int32_t> low, Vec3i lowDims, std::span<const int32_t> details,
                              std::vector<int32_t>& out) {
    const size_t oct = size_t(lowDims.product());
    VOXWALL_CHECK(low.size() == oct && details.size() == 7 * oct);
    const Vec3i d = lowDims * 2;
    out.resize(size_t(d.product()));
    thread_local std::vector<int32_t> tmp;
    if (tmp.size() < out.size()) tmp.resize(out.size());
    insertOctant(out.data(), low.data(), d, 0);
    for (int o = 1; o < 8; ++o)
        insertOctant(out.data(), details.data() + size_t(o - 1) * oct, d, o);
    inverseStepInPlace(out.data(), tmp.data(), d);
}

}  // namespace voxwall::wavelet
