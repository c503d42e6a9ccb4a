#include "voxwall/wavelet/HaarPyramid.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "voxwall/core/Error.h"

namespace voxwall::wavelet {
namespace {

// Lifting of two rows element-wise: a from rowA, b from rowB, offset c = (x + parity) & 1.
// Arithmetic is in C: a + b + 1 fits, since samples and coefficients are bounded (see header).
template <class C>
inline void liftRows(const C* __restrict a, const C* __restrict b, C* __restrict lo,
                     C* __restrict hi, int64_t n, int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const C c = C((x + parity) & 1);
        lo[x] = C(C(a[x] + b[x] + c) >> 1);
        hi[x] = C(a[x] - b[x]);
    }
}

// One forward step on block `in` of dims d (all even), octant layout: the result, [L|H] halves
// along every axis, is in `tmp` (`out` is scratch for the y pass; no copy back).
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
            liftRows(a, a + nx, out + (z * ny + j) * nx, out + (z * ny + hy + j) * nx, nx,
                     int((j + z) & 1));
        }
    }
    // z: pairs of planes, out -> tmp.
    const int64_t plane = nx * ny;
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t y = 0; y < ny; ++y) {
            const C* a = out + (2 * k * ny + y) * nx;
            liftRows(a, a + plane, tmp + (k * ny + y) * nx, tmp + ((hz + k) * ny + y) * nx, nx,
                     int((y + k) & 1));
        }
    }
}

// The inverse S-transform of one pair: from low-pass l and high-pass h (offset c) back to a, b.
template <class C>
inline void unlift(C l, C h, C c, C& a, C& b) {
    const C s = C(2 * l + ((h + c) & 1) - c);  // a + b
    a = C(C(s + h) >> 1);
    b = C(C(s - h) >> 1);
}

// One inverse step fused over all three axes. Output rows (2j, 2k), (2j+1, 2k), (2j, 2k+1) and
// (2j+1, 2k+1) (y, z) depend only on row (j, k) of the eight octants, so each group of four
// output rows is made from eight contiguous input rows in one pass: undo z, then y, per octant
// half-row (x low and x high halves are independent until the x step), then x, interleaving the
// two halves. Every coefficient is read once and every output value written once, all with unit
// stride and no scratch; the arithmetic is exactly that of the axis-by-axis inverse (z, y, x).
//
// Offsets c, as in the forward transform: the z step at output (x, y, k) uses (x + y + k) & 1,
// the y step at (x, j, z) uses (x + j + z) & 1, the x step at (i, y, z) uses (i + y + z) & 1;
// here x = ox * hx + i and y = oy * hy + j for the octant half-rows.
template <class C, class Out, class Store>
inline void unliftRowGroup(const C* __restrict s0, const C* __restrict s1, const C* __restrict s2,
                           const C* __restrict s3, const C* __restrict s4, const C* __restrict s5,
                           const C* __restrict s6, const C* __restrict s7, Out* __restrict o00,
                           Out* __restrict o01, Out* __restrict o10, Out* __restrict o11,
                           int64_t hx, int pz0, int pz1, int py0, int py1, Store store) {
    // s<o>: octant o's row (bit 0 = x, bit 1 = y, bit 2 = z high half); o<zz><yb>: output row
    // (2j + yb, 2k + zz). pz<ox>: z-step offset parity of octant half ox for oy = 0 (oy = 1 adds
    // hy); py<ox>: y-step parity for zz = 0 (zz = 1 flips it). Both include ox * hx.
    for (int64_t i = 0; i < hx; ++i) {
        const C ci = C(i & 1);
        C y00[2], y01[2], y10[2], y11[2];  // [ox]: y-step outputs (zz, yb)
        {
            // ox = 0: octants 0 (oy0 oz0), 2 (oy1 oz0), 4 (oy0 oz1), 6 (oy1 oz1)
            C z0a, z1a, z0b, z1b;  // z<zz><oy: a = 0, b = 1>
            unlift(s0[i], s4[i], C(ci ^ C(pz0 & 1)), z0a, z1a);
            unlift(s2[i], s6[i], C(ci ^ C((pz0 >> 1) & 1)), z0b, z1b);
            unlift(z0a, z0b, C(ci ^ C(py0)), y00[0], y01[0]);
            unlift(z1a, z1b, C(ci ^ C(py0 ^ 1)), y10[0], y11[0]);
        }
        {
            C z0a, z1a, z0b, z1b;
            unlift(s1[i], s5[i], C(ci ^ C(pz1 & 1)), z0a, z1a);
            unlift(s3[i], s7[i], C(ci ^ C((pz1 >> 1) & 1)), z0b, z1b);
            unlift(z0a, z0b, C(ci ^ C(py1)), y00[1], y01[1]);
            unlift(z1a, z1b, C(ci ^ C(py1 ^ 1)), y10[1], y11[1]);
        }
        C a, b;
        unlift(y00[0], y00[1], ci, a, b);
        o00[2 * i] = store(a);
        o00[2 * i + 1] = store(b);
        unlift(y01[0], y01[1], C(ci ^ 1), a, b);
        o01[2 * i] = store(a);
        o01[2 * i + 1] = store(b);
        unlift(y10[0], y10[1], C(ci ^ 1), a, b);
        o10[2 * i] = store(a);
        o10[2 * i + 1] = store(b);
        unlift(y11[0], y11[1], ci, a, b);
        o11[2 * i] = store(a);
        o11[2 * i + 1] = store(b);
    }
}

template <class C, class Out, class Store>
void inverseFused(const C* low, const C* details, Vec3i h, Out* out, int64_t rowStride,
                  int64_t planeStride, Store store) {
    const int64_t hx = h.x, hy = h.y, hz = h.z, oct = h.product();
    const C* src[8] = {low};
    for (int o = 1; o < 8; ++o) src[o] = details + (o - 1) * oct;
    for (int64_t k = 0; k < hz; ++k) {
        for (int64_t j = 0; j < hy; ++j) {
            const int64_t r = (k * hy + j) * hx;
            Out* o00 = out + 2 * k * planeStride + 2 * j * rowStride;
            // z parity (x + y + k) at i = 0, packed: bit 0 for oy = 0, bit 1 for oy = 1.
            auto pz = [&](int64_t ox) {
                const int64_t base = ox * hx + j + k;
                return int((base & 1) | (((base + hy) & 1) << 1));
            };
            const int py0 = int(j & 1), py1 = int((hx + j) & 1);
            unliftRowGroup(src[0] + r, src[1] + r, src[2] + r, src[3] + r, src[4] + r, src[5] + r,
                           src[6] + r, src[7] + r, o00, o00 + rowStride, o00 + planeStride,
                           o00 + planeStride + rowStride, hx, pz(0), pz(1), py0, py1, store);
        }
    }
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
    int64_t blockOffset(Vec3i d, int64_t y, int64_t z) const {
        return ((z + oz) * d.y + (y + oy)) * d.x + ox;
    }
    int64_t compactOffset(int64_t y, int64_t z) const { return (z * h.y + y) * h.x; }
};

template <class C>
void extractOctant(const C* block, C* compact, Vec3i d, int o) {
    const Octant q(d, o);
    for (int64_t z = 0; z < q.h.z; ++z)
        for (int64_t y = 0; y < q.h.y; ++y)
            std::memcpy(compact + q.compactOffset(y, z), block + q.blockOffset(d, y, z),
                        size_t(q.h.x) * sizeof(C));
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
    VOXWALL_CHECK(data.size() == size_t(dims.product()));
    std::vector<std::vector<C>> bands;
    forwardInto(data.data(), dims, levels, bands);
    return bands;
}

template <class C>
void HaarPyramid<C>::forwardInto(C* data, Vec3i dims, int levels,
                                 std::vector<std::vector<C>>& bands) {
    const int64_t m = int64_t{1} << levels;
    VOXWALL_CHECK(dims.x % m == 0 && dims.y % m == 0 && dims.z % m == 0);
    const size_t count = size_t(dims.product());
    bands.resize(size_t(levels) + 1);
    // Scratch reused across bricks on this thread: fresh zeroed pages per brick cost more than
    // the transform itself.
    thread_local std::vector<C> block, tmp;
    if (block.size() < count) {
        block.resize(count);
        tmp.resize(count);
    }
    Vec3i d = dims;
    C* cur = data;
    for (int s = 0; s < levels; ++s) {
        forwardStep(cur, block.data(), tmp.data(), d);  // result in tmp
        const Vec3i h{d.x / 2, d.y / 2, d.z / 2};
        const size_t oct = size_t(h.product());
        auto& detail = bands[size_t(levels - s)];
        detail.resize(7 * oct);
        for (int o = 1; o < 8; ++o)
            extractOctant(tmp.data(), detail.data() + size_t(o - 1) * oct, d, o);
        extractOctant(tmp.data(), cur, d, 0);  // the low-low-low octant is the next block
        d = h;
    }
    bands[0].assign(cur, cur + d.product());
}

template <class C>
void HaarPyramid<C>::inverseStep(std::span<const C> low, Vec3i lowDims, std::span<const C> details,
                                 std::vector<C>& out) {
    out.resize(8 * size_t(lowDims.product()));
    inverseStepTo(low, lowDims, details, out.data());
}

template <class C>
void HaarPyramid<C>::inverseStepTo(std::span<const C> low, Vec3i lowDims,
                                   std::span<const C> details, C* out) {
    const size_t oct = size_t(lowDims.product());
    VOXWALL_CHECK(low.size() == oct && details.size() == 7 * oct);
    const int64_t nx = 2 * lowDims.x, ny = 2 * lowDims.y;
    inverseFused(low.data(), details.data(), lowDims, out, nx, nx * ny, [](C v) { return v; });
}

template <class C>
template <class T>
void HaarPyramid<C>::inverseStepToSamples(std::span<const C> low, Vec3i lowDims,
                                          std::span<const C> details, T* out, int64_t rowStride,
                                          int64_t planeStride, C maxValue) {
    const size_t oct = size_t(lowDims.product());
    VOXWALL_CHECK(low.size() == oct && details.size() == 7 * oct);
    VOXWALL_CHECK(maxValue >= 0 && int64_t(maxValue) <= int64_t(std::numeric_limits<T>::max()));
    inverseFused(low.data(), details.data(), lowDims, out, rowStride, planeStride,
                 [maxValue](C v) { return T(std::clamp<C>(v, C(0), maxValue)); });
}

template class HaarPyramid<int16_t>;
template class HaarPyramid<int32_t>;
template void HaarPyramid<int16_t>::inverseStepToSamples<uint8_t>(std::span<const int16_t>, Vec3i,
                                                                  std::span<const int16_t>,
                                                                  uint8_t*, int64_t, int64_t,
                                                                  int16_t);
template void HaarPyramid<int32_t>::inverseStepToSamples<uint16_t>(std::span<const int32_t>, Vec3i,
                                                                   std::span<const int32_t>,
                                                                   uint16_t*, int64_t, int64_t,
                                                                   int32_t);

}  // namespace voxwall::wavelet
