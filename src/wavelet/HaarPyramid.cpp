#include "voxwall/wavelet/HaarPyramid.h"

#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall::wavelet {
namespace {

// Lifting of two rows element-wise: a from rowA, b from rowB, offset c = (x + parity) & 1.
// Arithmetic is in C: a + b + 1 fits, since samples and coefficients are bounded (see header).
template <class C>
inline void liftRows(const C* __restrict a, const C* __restrict b, C* __restrict lo, C* __restrict hi, int64_t n,
                     int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const C c = C((x + parity) & 1);
        lo[x] = C(C(a[x] + b[x] + c) >> 1);
        hi[x] = C(a[x] - b[x]);
    }
}

template <class C>
inline void unliftRows(const C* __restrict lo, const C* __restrict hi, C* __restrict a, C* __restrict b, int64_t n,
                       int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const C c = C((x + parity) & 1);
        const C h = hi[x];
        const C s = C(2 * lo[x] + ((h + c) & 1) - c);  // a + b
        a[x] = C(C(s + h) >> 1);
        b[x] = C(C(s - h) >> 1);
    }
}

// One forward step on block `in` of dims d (all even) into `out` (same dims), octant layout:
// after it, out holds [L|H] halves along every axis.
template <class C>
void forwardStep(const C* in, C* out, C* tmp, Vec3i d) {
    const int64_t nx = d.x, ny = d.y, nz = d.z, hx = nx / 2, hy = ny / 2, hz = nz / 2;
    // x: deinterleave pairs within each row, in -> tmp.
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t y = 0; y < ny; ++y) {
            const C* row = in + (z * ny + y) * nx;
            C* lo = tmp + (z * ny + y) * nx;
            C* hi = lo + hx;
            const int parity = int((y + z) & 1);
            for (int64_t i = 0; i < hx; ++i) {
                const C a = row[2 * i], b = row[2 * i + 1];
                const C c = C((i + parity) & 1);
                lo[i] = C(C(a + b + c) >> 1);
                hi[i] = C(a - b);
            }
        }
    }
    // y: pairs of rows, tmp -> out.
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t j = 0; j < hy; ++j) {
            const C* a = tmp + (z * ny + 2 * j) * nx;
            liftRows(a, a + nx, out + (z * ny + j) * nx, out + (z * ny + hy + j) * nx, nx, int((j + z) & 1));
        }
    }
    // z: pairs of planes, out -> tmp, then copy back so the result is in `out`.
    const int64_t plane = nx * ny;
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t y = 0; y < ny; ++y) {
            const C* a = out + (2 * k * ny + y) * nx;
            liftRows(a, a + plane, tmp + (k * ny + y) * nx, tmp + ((hz + k) * ny + y) * nx, nx,
                     int((y + k) & 1));
        }
    }
    std::memcpy(out, tmp, size_t(d.product()) * sizeof(C));
}

template <class C>
void inverseStepInPlace(C* buf, C* tmp, Vec3i d) {
    const int64_t nx = d.x, ny = d.y, nz = d.z, hx = nx / 2, hy = ny / 2, hz = nz / 2;
    const int64_t plane = nx * ny;
    // z
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t y = 0; y < ny; ++y) {
            C* a = tmp + (2 * k * ny + y) * nx;
            unliftRows(buf + (k * ny + y) * nx, buf + ((hz + k) * ny + y) * nx, a, a + plane, nx,
                       int((y + k) & 1));
        }
    }
    // y
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t j = 0; j < hy; ++j) {
            C* a = buf + (z * ny + 2 * j) * nx;
            unliftRows(tmp + (z * ny + j) * nx, tmp + (z * ny + hy + j) * nx, a, a + nx, nx,
                       int((j + z) & 1));
        }
    }
    // x
    for (int64_t z = 0; z < nz; ++z) {
        for (int64_t y = 0; y < ny; ++y) {
            const C* lo = buf + (z * ny + y) * nx;
            const C* hi = lo + hx;
            C* row = tmp + (z * ny + y) * nx;
            const int parity = int((y + z) & 1);
            for (int64_t i = 0; i < hx; ++i) {
                const C c = C((i + parity) & 1);
                const C h = hi[i];
                const C s = C(2 * lo[i] + ((h + c) & 1) - c);
                row[2 * i] = C(C(s + h) >> 1);
                row[2 * i + 1] = C(C(s - h) >> 1);
            }
        }
    }
    std::memcpy(buf, tmp, size_t(d.product()) * sizeof(C));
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

template <class C>
void extractOctant(const C* block, C* compact, Vec3i d, int o) {
    const Octant q(d, o);
    for (int64_t z = 0; z < q.h.z; ++z)
        for (int64_t y = 0; y < q.h.y; ++y)
            std::memcpy(compact + q.compactOffset(y, z), block + q.blockOffset(d, y, z), size_t(q.h.x) * sizeof(C));
}

template <class C>
void insertOctant(C* block, const C* compact, Vec3i d, int o) {
    const Octant q(d, o);
    for (int64_t z = 0; z < q.h.z; ++z)
        for (int64_t y = 0; y < q.h.y; ++y)
            std::memcpy(block + q.blockOffset(d, y, z), compact + q.compactOffset(y, z), size_t(q.h.x) * sizeof(C));
}

}  // namespace

template <class C>
size_t HaarPyramid<C>::bandSize(Vec3i dims, int levels, int band) {
    if (band == 0) return size_t(ceilDiv(dims, int64_t{1} << levels).product());
    const int finerLevel = levels - band;  // this band refines to finerLevel
    return 7 * size_t(ceilDiv(dims, int64_t{1} << (finerLevel + 1)).product());
}

template <class C>
std::vector<std::vector<C>> HaarPyramid<C>::forward(std::vector<C>& data, Vec3i dims, int levels) {
    const int64_t m = int64_t{1} << levels;
    VOXWALL_CHECK(dims.x % m == 0 && dims.y % m == 0 && dims.z % m == 0);
    VOXWALL_CHECK(data.size() == size_t(dims.product()));
    std::vector<std::vector<C>> bands(size_t(levels) + 1);
    // Scratch reused across bricks on this thread: fresh zeroed pages per brick cost more than
    // the transform itself.
    thread_local std::vector<C> block, tmp;
    if (block.size() < data.size()) {
        block.resize(data.size());
        tmp.resize(data.size());
    }
    Vec3i d = dims;
    C* cur = data.data();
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

template <class C>
void HaarPyramid<C>::inverseStep(std::span<const C> low, Vec3i lowDims, std::span<const C> details, std::vector<C>& out) {
    const size_t oct = size_t(lowDims.product());
    VOXWALL_CHECK(low.size() == oct && details.size() == 7 * oct);
    const Vec3i d = lowDims * 2;
    out.resize(size_t(d.product()));
    thread_local std::vector<C> tmp;
    if (tmp.size() < out.size()) tmp.resize(out.size());
    insertOctant(out.data(), low.data(), d, 0);
    for (int o = 1; o < 8; ++o)
        insertOctant(out.data(), details.data() + size_t(o - 1) * oct, d, o);
    inverseStepInPlace(out.data(), tmp.data(), d);
}

template class HaarPyramid<int16_t>;
template class HaarPyramid<int32_t>;

}  // namespace voxwall::wavelet
