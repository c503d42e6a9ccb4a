// CpuRayCasterSimd.cpp — the CPU ray caster's loops vectorised with Google Highway (N = the
// lanes of the widest target the CPU has, chosen at run time through HWY_DYNAMIC_DISPATCH),
// straight from the uint8/uint16 level data:
//
// - marchPacket (composite, MIP): packets of N neighbouring rays, one lane per ray; each turn
//   every live lane takes its own ray's next scalar step (castRay, CpuRayCasterKernel.h: a sample
//   on its next plane or a skip past an empty cell), so a gather reads neighbouring rays' voxels,
//   which share cache lines, and the composite is the scalar loop's, lane by lane. Voxels are
//   prefetched a few steps ahead (rays along z go from slice to slice, beyond the hardware
//   prefetcher's reach).
// - marchRay (iso; rays that need a pow() per sample): one ray at a time, N consecutive samples
//   of it together; the composite over them is a transmittance prefix product across lanes.
//
// Reads: one 32-bit gather at voxel (x0, y, z) holds both x0 and x0 + 1 (x0 is kept <= nx - 2, the
// fraction then 1 at the last voxel), so a trilinear sample is 4 gathers, not 8. uint8 reads
// near the end of the data are shifted back so no gather passes the last byte.
#include <type_traits>

#include "CpuRayCasterKernel.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "CpuRayCasterSimd.cpp"
#include <hwy/cache_control.h>
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace voxwall::render::cpu::HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using VU = hn::Vec<DU>;

/// The level data as Highway reads it: byte strides and the last safe gather offset.
template <class T>
struct SimdVolume {
    const uint32_t* base;    ///< the samples, read 4 bytes at a byte offset
    VF maxX, maxY, maxZ;     ///< n - 1 (clamp to edge)
    VI lastX, lastY, lastZ;  ///< n - 2 (x0 <= n - 2, so x0 + 1 is always in the volume)
    VI sx, sy, sz;           ///< byte strides
    VI maxOffset;            ///< bytes - 4: the last offset a 4-byte read may start at
    VU mask;                 ///< one sample's bits
    /// Lane shifts for prefix products: lane i takes lane i - 2^s (kShifts steps cover N).
    static constexpr int kShifts = 5;
    using Shift = decltype(hn::SetTableIndices(DF(), static_cast<const int32_t*>(nullptr)));
    Shift shift[kShifts];

    explicit SimdVolume(const Texels<T>& v, size_t bytes) {
        const DF df;
        const DI di;
        base = reinterpret_cast<const uint32_t*>(v.data);
        maxX = hn::Set(df, float(v.nx - 1));
        maxY = hn::Set(df, float(v.ny - 1));
        maxZ = hn::Set(df, float(v.nz - 1));
        lastX = hn::Set(di, v.nx - 2);
        lastY = hn::Set(di, v.ny - 2);
        lastZ = hn::Set(di, v.nz - 2);
        sx = hn::Set(di, int32_t(sizeof(T)));
        sy = hn::Set(di, int32_t(v.sy * sizeof(T)));
        sz = hn::Set(di, int32_t(v.sz * sizeof(T)));
        maxOffset = hn::Set(di, int32_t(bytes - 4));
        mask = hn::Set(DU(), sizeof(T) == 1 ? 0xffu : 0xffffu);
        HWY_ALIGN int32_t idx[hn::MaxLanes(DF())];
        const int n = int(hn::Lanes(df));
        for (int st = 0; st < kShifts; ++st) {
            for (int i = 0; i < n; ++i) idx[i] = std::max(i - (1 << st), 0);
            shift[st] = hn::SetTableIndices(df, idx);
        }
    }

    /// Lane i: the product of lanes 0..i of p.
    HWY_INLINE VF prefixProduct(VF p) const {
        const DF df;
        const VF one = hn::Set(df, 1.0f);
        const size_t n = hn::Lanes(df);
        for (int st = 0; st < kShifts && (size_t(1) << st) < n; ++st)
            p = hn::Mul(p, hn::IfThenElse(hn::FirstN(df, size_t(1) << st), one,
                                          hn::TableLookupLanes(p, shift[st])));
        return p;
    }
    /// Lane i: lane i - 1 of p, lane 0: 1.
    HWY_INLINE VF shiftOne(VF p) const {
        const DF df;
        if (hn::Lanes(df) == 1) return hn::Set(df, 1.0f);
        return hn::IfThenElse(hn::FirstN(df, 1), hn::Set(df, 1.0f),
                              hn::TableLookupLanes(p, shift[0]));
    }

    /// The samples at byte offset `off` and the next one along x. kLastRow: the read may be in
    /// the volume's last row (y0 + 1, z0 + 1), where 4 bytes of uint8 data can pass the end; the
    /// other rows have a row after them.
    template <bool kLastRow>
    HWY_INLINE void pair(VI off, VF& lo, VF& hi) const {
        const DF df;
        const DI di;
        const DU du;
        VU w;
        if constexpr (sizeof(T) == 1 && kLastRow) {
            // A 4-byte read at the last voxels would pass the end: read earlier and shift.
            const VI safe = hn::Min(off, maxOffset);
            w = hn::GatherOffset(du, base, safe);
            w = w >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(off, safe)));
        } else {
            w = hn::GatherOffset(du, base, off);  // x0 <= nx - 2: both samples are in the data
        }
        constexpr int kBits = 8 * int(sizeof(T));
        lo = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, mask)));
        hi = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<kBits>(w), mask)));
    }

    /// Asks the cache for the voxels around lanes 0 and N - 1 of (x, y, z), where a packet of
    /// rays will sample a few steps on: rays along z step from slice to slice, 100 kB apart,
    /// which the hardware prefetcher does not follow.
    HWY_INLINE void prefetch(VF x, VF y, VF z) const {
        const DF df;
        const DI di;
        const VF zero = hn::Zero(df);
        const VI x0 = hn::Min(hn::ConvertTo(di, hn::Min(hn::Max(x, zero), maxX)), lastX);
        const VI y0 = hn::Min(hn::ConvertTo(di, hn::Min(hn::Max(y, zero), maxY)), lastY);
        const VI z0 = hn::Min(hn::ConvertTo(di, hn::Min(hn::Max(z, zero), maxZ)), lastZ);
        const VI off = hn::Add(hn::Add(hn::Mul(x0, sx), hn::Mul(y0, sy)), hn::Mul(z0, sz));
        HWY_ALIGN int32_t o[hn::MaxLanes(DF())];
        hn::Store(off, di, o);
        const char* b = reinterpret_cast<const char*>(base);
        const size_t last = hn::Lanes(df) - 1;
        const int32_t dy = hn::GetLane(sy), dz = hn::GetLane(sz);
        for (const size_t l : {size_t(0), last}) {
            hwy::Prefetch(b + o[l]);
            hwy::Prefetch(b + o[l] + dy);
            hwy::Prefetch(b + o[l] + dz);
            hwy::Prefetch(b + o[l] + dy + dz);
        }
    }

    /// Trilinear samples at texel coordinates (x, y, z), GL's clamp to edge.
    HWY_INLINE VF linear(VF x, VF y, VF z) const {
        const DF df;
        const DI di;
        const VF zero = hn::Zero(df);
        x = hn::Min(hn::Max(x, zero), maxX);
        y = hn::Min(hn::Max(y, zero), maxY);
        z = hn::Min(hn::Max(z, zero), maxZ);
        const VI x0 = hn::Min(hn::ConvertTo(di, x), lastX);
        const VI y0 = hn::Min(hn::ConvertTo(di, y), lastY);
        const VI z0 = hn::Min(hn::ConvertTo(di, z), lastZ);
        const VF fx = hn::Sub(x, hn::ConvertTo(df, x0));
        const VF fy = hn::Sub(y, hn::ConvertTo(df, y0));
        const VF fz = hn::Sub(z, hn::ConvertTo(df, z0));
        const VI off = hn::Add(hn::Add(hn::Mul(x0, sx), hn::Mul(y0, sy)), hn::Mul(z0, sz));
        VF a, b;
        pair<false>(off, a, b);
        const VF c00 = hn::MulAdd(fx, hn::Sub(b, a), a);
        pair<false>(hn::Add(off, sy), a, b);
        const VF c10 = hn::MulAdd(fx, hn::Sub(b, a), a);
        pair<false>(hn::Add(off, sz), a, b);
        const VF c01 = hn::MulAdd(fx, hn::Sub(b, a), a);
        pair<true>(hn::Add(hn::Add(off, sy), sz), a, b);
        const VF c11 = hn::MulAdd(fx, hn::Sub(b, a), a);
        const VF c0 = hn::MulAdd(fy, hn::Sub(c10, c00), c00);
        const VF c1 = hn::MulAdd(fy, hn::Sub(c11, c01), c01);
        return hn::MulAdd(fz, hn::Sub(c1, c0), c0);
    }
};

/// One ray of a block between segments: castRay's locals (CpuRayCasterKernel.h).
struct RayState {
    glm::vec3 o, d, texO, texD, cellO, cellD;
    float so, sd, j, lenUnits;
    const float* alphaTable;
    bool corrected, active;
    int k, kEnd, guard;
    glm::vec4 acc;
    float tPrev, vPrev, vMax;
    glm::ivec3 lastCell;
    uint64_t taken;
};

template <Mode kMode>
void startRay(const RayContext& c, const Ray& ray, RayState& r) {
    r.active = ray.hits();
    r.acc = glm::vec4(0.0f);
    r.taken = 0;
    if (!r.active) return;
    r.o = ray.o;
    r.d = ray.d;
    r.so = glm::dot(c.planeNormal, r.o);
    r.sd = glm::dot(c.planeNormal, r.d);
    r.j = ray.jitter;
    r.k = int(std::ceil((r.so + ray.tEnter * r.sd - c.c0) / c.dc - r.j));
    r.kEnd = int(std::floor((r.so + ray.tExit * r.sd - c.c0) / c.dc - r.j));
    r.guard = 0;
    const float len = ray.step(c);
    r.lenUnits = len / c.opacityUnit;
    r.alphaTable = c.lut.alpha;
    r.corrected = c.s.lutStep > 0;
    if constexpr (kMode == Mode::Composite) {
        if (!r.corrected && (r.alphaTable = c.steps.find(len))) r.corrected = true;
    }
    r.texO = r.o * c.texA + c.texB;
    r.texD = r.d * c.texA;
    r.cellO = r.o * c.gridScale;
    r.cellD = r.d * c.gridScale;
    r.tPrev = -1;
    r.vPrev = 0;
    r.vMax = 0;
    r.lastCell = glm::ivec3(-1);
}

/// Ends a ray: its colour in r.acc (MIP classifies its maximum here).
template <Mode kMode>
void finishRay(const RayContext& c, RayState& r) {
    r.active = false;
    if constexpr (kMode == Mode::Mip) {
        const glm::vec4 col = c.lut(r.vMax * c.vScale + c.vOffset);
        r.acc = col.a > 0 ? glm::vec4(glm::vec3(col), 1.0f) : glm::vec4(0.0f);
    }
}

/// castRay (CpuRayCasterKernel.h) with the samples taken N at a time, resumable: marches r on
/// by about `budget` samples (or skips), then returns; finishRay() once the ray is done.
template <class T, Mode kMode>
void marchRay(const RayContext& c, const Texels<T>& vol, const SimdVolume<T>& sv, RayState& r,
              int budget) {
    const DF df;
    const DI di;
    const int n = int(hn::Lanes(df));
    constexpr size_t kMax = hn::MaxLanes(DF());
    HWY_ALIGN float tb[kMax], vb[kMax], rb[kMax], gb[kMax], bb[kMax], ab[kMax];
    const glm::ivec3 cellMax = c.gridSize - 1;
    const float so = r.so, sd = r.sd, j = r.j;

    const VF iota = hn::Iota(df, 0.0f);
    const VF vc0 = hn::Set(df, c.c0), vdc = hn::Set(df, c.dc), vj = hn::Set(df, j);
    const VF vso = hn::Set(df, so), vsd = hn::Set(df, sd);
    const VF oX = hn::Set(df, r.texO.x), oY = hn::Set(df, r.texO.y), oZ = hn::Set(df, r.texO.z);
    const VF dX = hn::Set(df, r.texD.x), dY = hn::Set(df, r.texD.y), dZ = hn::Set(df, r.texD.z);
    const VF vScale = hn::Set(df, c.vScale), vOffset = hn::Set(df, c.vOffset);
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f), lutMax = hn::Set(df, float(kLut - 1));
    const VI lutLast = hn::Set(di, kLut - 2);
    const float* lutF = reinterpret_cast<const float*>(c.lut.e);

    for (int spent = 0; spent < budget;) {
        if (!(r.k <= r.kEnd && r.guard < 65536)) return finishRay<kMode>(c, r);
        if constexpr (kMode != Mode::Mip) {
            if (c.visible) {
                // The scalar loop's skip, checked once per packet at its first sample.
                const float t = (c.c0 + (float(r.k) + j) * c.dc - so) / sd;
                const glm::ivec3 cell(
                    std::min(int(std::max(r.cellO.x + t * r.cellD.x, 0.0f)), cellMax.x),
                    std::min(int(std::max(r.cellO.y + t * r.cellD.y, 0.0f)), cellMax.y),
                    std::min(int(std::max(r.cellO.z + t * r.cellD.z, 0.0f)), cellMax.z));
                if (cell != r.lastCell &&
                    !c.visible[(size_t(cell.z) * size_t(c.gridSize.y) + size_t(cell.y)) *
                                   size_t(c.gridSize.x) +
                               size_t(cell.x)]) {
                    const float tc = cellExit(c, r.o, r.d, cell);
                    r.k = std::max(r.k + 1, int(std::ceil((so + tc * sd - c.c0) / c.dc - j)));
                    r.tPrev = -1;
                    ++r.guard;
                    ++spent;
                    continue;
                }
                r.lastCell = cell;
            }
        }
        const int m = std::min({n, r.kEnd - r.k + 1, 65536 - r.guard});
        const auto valid = hn::FirstN(df, size_t(m));
        const VF kf = hn::Add(hn::Set(df, float(r.k)), iota);
        const VF t = hn::Div(hn::Sub(hn::Add(vc0, hn::Mul(hn::Add(kf, vj), vdc)), vso), vsd);
        const VF v = sv.linear(hn::MulAdd(t, dX, oX), hn::MulAdd(t, dY, oY), hn::MulAdd(t, dZ, oZ));
        if constexpr (kMode == Mode::Composite) {
            VF u = hn::MulAdd(v, vScale, vOffset);
            u = hn::Mul(hn::Min(hn::Max(u, zero), one), lutMax);
            const VI i = hn::Min(hn::ConvertTo(di, u), lutLast);
            const VF w = hn::Sub(u, hn::ConvertTo(df, i));
            const VI i4 = hn::ShiftLeft<2>(i);
            const VI four = hn::Set(di, 4);
            VF a0, a1;
            if (r.alphaTable) {
                a0 = hn::GatherIndex(df, r.alphaTable, i);
                a1 = hn::GatherIndex(df, r.alphaTable, hn::Add(i, hn::Set(di, 1)));
            } else {
                const VI i3 = hn::Add(i4, hn::Set(di, 3));
                a0 = hn::GatherIndex(df, lutF, i3);
                a1 = hn::GatherIndex(df, lutF, hn::Add(i3, four));
            }
            const VF al = hn::IfThenElseZero(valid, hn::MulAdd(w, hn::Sub(a1, a0), a0));
            if (!hn::AllFalse(df, hn::Gt(al, zero))) {
                auto channel = [&](int ch) {
                    const VI ic = hn::Add(i4, hn::Set(di, ch));
                    const VF e0 = hn::GatherIndex(df, lutF, ic);
                    const VF e1 = hn::GatherIndex(df, lutF, hn::Add(ic, four));
                    return hn::MulAdd(w, hn::Sub(e1, e0), e0);
                };
                const VF red = channel(0), green = channel(1), blue = channel(2);
                if (r.corrected) {
                    // Front to back over the packet at once: with the transmittance T before
                    // each sample (a prefix product of 1 - alpha), the colour gains T a c and
                    // the opacity is 1 - T after the last sample; the scalar loop's sums.
                    const VF tIn = hn::Set(df, 1.0f - r.acc.a);
                    const VF after = hn::Mul(tIn, sv.prefixProduct(hn::Sub(one, al)));
                    const VF before = sv.shiftOne(after);
                    const VF before0 = hn::IfThenElse(hn::FirstN(df, 1), tIn, before);
                    VF wgt = hn::Mul(before0, al);
                    hn::Store(after, df, ab);
                    const intptr_t l = hn::FindFirstTrue(
                        df, hn::And(valid, hn::Ge(hn::Sub(one, after), hn::Set(df, c.opaque))));
                    if (l >= 0) wgt = hn::IfThenElseZero(hn::FirstN(df, size_t(l) + 1), wgt);
                    r.acc.r += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, red)));
                    r.acc.g += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, green)));
                    r.acc.b += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, blue)));
                    r.acc.a = 1.0f - ab[l >= 0 ? l : m - 1];
                    if (l >= 0) {
                        r.taken += uint64_t(l + 1);
                        return finishRay<kMode>(c, r);
                    }
                } else {
                    // A step without a table: pow() per sample, one after the other.
                    hn::Store(red, df, rb);
                    hn::Store(green, df, gb);
                    hn::Store(blue, df, bb);
                    hn::Store(al, df, ab);
                    glm::vec4 acc = r.acc;
                    for (int l = 0; l < m; ++l) {
                        const float a = ab[l];
                        if (!(a > 0)) continue;
                        const float ac = 1.0f - std::pow(std::max(1.0f - a, 0.0f), r.lenUnits);
                        acc += (1.0f - acc.a) * glm::vec4(rb[l] * ac, gb[l] * ac, bb[l] * ac, ac);
                        if (acc.a >= c.opaque) {
                            r.acc = acc;
                            r.taken += uint64_t(l + 1);
                            return finishRay<kMode>(c, r);
                        }
                    }
                    r.acc = acc;
                }
            }
        } else if constexpr (kMode == Mode::Mip) {
            r.vMax =
                std::max(r.vMax, hn::GetLane(hn::MaxOfLanes(df, hn::IfThenElseZero(valid, v))));
        } else {
            const auto hit = hn::And(hn::Ge(v, hn::Set(df, c.isoRaw)), valid);
            hn::Store(t, df, tb);
            hn::Store(v, df, vb);
            const intptr_t l = hn::FindFirstTrue(df, hit);
            if (l >= 0) {
                if (l > 0) {
                    r.tPrev = tb[l - 1];
                    r.vPrev = vb[l - 1];
                }
                const float raw = vb[l], th0 = tb[l];
                // Refine the crossing between the previous sample and this one.
                const float th =
                    r.tPrev >= 0 && raw > r.vPrev
                        ? r.tPrev + (th0 - r.tPrev) * (c.isoRaw - r.vPrev) / (raw - r.vPrev)
                        : th0;
                r.taken += uint64_t(l + 1);
                r.acc = isoColor<T, true>(c, vol, r.texO + th * r.texD, r.d);
                return finishRay<kMode>(c, r);
            }
            r.tPrev = tb[m - 1];
            r.vPrev = vb[m - 1];
        }
        r.taken += uint64_t(m);
        r.k += m;
        r.guard += m;
        spent += m;
    }
}

/// castRay (CpuRayCasterKernel.h) for up to N rays at once, one lane per ray: each turn every
/// live lane takes its ray's next scalar step (a sample, or a skip past an empty cell), so a
/// gather reads N neighbouring rays' voxels (near each other in memory) rather than N samples
/// of one ray, and the composite is the scalar loop's, lane by lane (no prefix products, no
/// reductions). Composite and MIP. Writes out[l] (acc, taken; active false); alone[l]: the ray
/// needs pow() per sample (no step table) and is left to the caller.
/// How far ahead of a packet's samples marchPacket prefetches, in steps (one every other step).
constexpr int kPrefetchSteps = 8;

template <class T, Mode kMode>
void marchPacket(const RayContext& c, const SimdVolume<T>& sv, const Ray* rays, int count,
                 RayState* out, bool* alone) {
    const DF df;
    const DI di;
    const DU du;
    constexpr size_t kMax = hn::MaxLanes(DF());
    const int n = int(hn::Lanes(df));
    // The rays' set-up (startRay's), lane by lane; lanes without a ray stay dead, with values
    // that keep every position finite and inside the volume.
    enum {
        kTexO,
        kTexD = 3,
        kCellO = 6,
        kCellD = 9,
        kO = 12,
        kD = 15,
        kT0 = 18,
        kDt,
        kSo,
        kSd,
        kJ,
        kF
    };
    HWY_ALIGN float f[kF][kMax];
    HWY_ALIGN int32_t ik[kMax], ikEnd[kMax], iAlpha[kMax], iLive[kMax];
    const bool fromLut = c.s.lutStep > 0;  // the LUT itself is corrected (orthographic)
    const float* alphaBase =
        fromLut ? (c.lut.alpha ? c.lut.alpha : reinterpret_cast<const float*>(c.lut.e) + 3)
                : c.steps.alphas;
    const int alphaStride = fromLut && !c.lut.alpha ? 4 : 1;
    for (int l = 0; l < n; ++l) {
        bool on = l < count && rays[l].hits();
        if (l < count) {
            alone[l] = false;
            out[l].active = false;
            out[l].acc = glm::vec4(0.0f);
            out[l].taken = 0;
        }
        const float* table = nullptr;
        if (on && kMode == Mode::Composite && !fromLut) {
            table = c.steps.find(rays[l].step(c));
            if (!table) alone[l] = true, on = false;
        }
        iLive[l] = on ? -1 : 0;
        if (!on) {
            for (int i = 0; i < kF; ++i) f[i][l] = 0;
            f[kSd][l] = 1;
            f[kD][l] = f[kD + 1][l] = f[kD + 2][l] = 1;
            ik[l] = 0;
            ikEnd[l] = -1;
            iAlpha[l] = 0;
            continue;
        }
        const Ray& r = rays[l];
        const float so = glm::dot(c.planeNormal, r.o), sd = glm::dot(c.planeNormal, r.d);
        ik[l] = int(std::ceil((so + r.tEnter * sd - c.c0) / c.dc - r.jitter));
        ikEnd[l] = int(std::floor((so + r.tExit * sd - c.c0) / c.dc - r.jitter));
        iAlpha[l] = table ? int32_t(table - c.steps.alphas) : 0;
        const glm::vec3 v[6] = {r.o * c.texA + c.texB, r.d * c.texA, r.o * c.gridScale,
                                r.d * c.gridScale,     r.o,          r.d};
        for (int i = 0; i < 6; ++i)
            for (int a = 0; a < 3; ++a) f[3 * i + a][l] = v[i][a];
        // t of plane k: (c0 + (k + j) dc - so) / sd = t0 + k dt.
        f[kT0][l] = (c.c0 + r.jitter * c.dc - so) / sd;
        f[kDt][l] = c.dc / sd;
        f[kSo][l] = so;
        f[kSd][l] = sd;
        f[kJ][l] = r.jitter;
    }
    auto ld = [&](int i) { return hn::Load(df, f[i]); };
    const VF oX = ld(kTexO), oY = ld(kTexO + 1), oZ = ld(kTexO + 2);
    const VF dX = ld(kTexD), dY = ld(kTexD + 1), dZ = ld(kTexD + 2);
    const VF t0 = ld(kT0), dt = ld(kDt);
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f), lutMax = hn::Set(df, float(kLut - 1));
    const VI oneI = hn::Set(di, 1), lutLast = hn::Set(di, kLut - 2), four = hn::Set(di, 4);
    const VI aOff = hn::Load(di, iAlpha), aStride = hn::Set(di, alphaStride);
    const VF vScale = hn::Set(df, c.vScale), vOffset = hn::Set(df, c.vOffset);
    const VF opaque = hn::Set(df, c.opaque);
    const float* lutF = reinterpret_cast<const float*>(c.lut.e);
    const bool skip = kMode != Mode::Mip && c.visible;
    const uint32_t* visBase = reinterpret_cast<const uint32_t*>(c.visible);
    const VI gx = hn::Set(di, c.gridSize.x), gy = hn::Set(di, c.gridSize.y);
    const VI cMaxX = hn::Set(di, c.gridSize.x - 1), cMaxY = hn::Set(di, c.gridSize.y - 1),
             cMaxZ = hn::Set(di, c.gridSize.z - 1);
    const VU byteMask = hn::Set(du, 0xffu);

    VI k = hn::Load(di, ik);
    const VI kEnd = hn::Load(di, ikEnd);
    auto live = hn::RebindMask(df, hn::Ne(hn::Load(di, iLive), hn::Zero(di)));
    VF accR = zero, accG = zero, accB = zero, accA = zero, vMax = zero;
    VI taken = hn::Zero(di);
    VI lastCell = hn::Set(di, -1);
    auto lastEmpty = hn::RebindMask(df, hn::Ne(lastCell, lastCell));  // all false
    for (int guard = 0; guard < 65536; ++guard) {
        live = hn::AndNot(hn::RebindMask(df, hn::Gt(k, kEnd)), live);
        if (hn::AllFalse(df, live)) break;
        const VF t = hn::MulAdd(hn::ConvertTo(df, k), dt, t0);
        auto take = live;
        if (skip) {
            // The scalar loop's cell test; the map is read only when a lane enters a new cell.
            // Truncation after clamping at 0 is floor.
            auto cellOf = [&](int a, VI cMax) {
                const VF x = hn::MulAdd(t, ld(kCellD + a), ld(kCellO + a));
                return hn::Min(hn::ConvertTo(di, hn::Max(x, zero)), cMax);
            };
            const VI cx = cellOf(0, cMaxX), cy = cellOf(1, cMaxY), cz = cellOf(2, cMaxZ);
            const VI cell = hn::Add(hn::Mul(hn::Add(hn::Mul(cz, gy), cy), gx), cx);
            if (!hn::AllTrue(di, hn::Eq(cell, lastCell))) {
                const VU w = hn::And(hn::GatherOffset(du, visBase, cell), byteMask);
                lastEmpty = hn::RebindMask(df, hn::Eq(w, hn::Zero(du)));
                lastCell = cell;
            }
            const auto empty = hn::And(live, lastEmpty);
            if (!hn::AllFalse(df, empty)) {
                // cellExit, lane by lane: where the ray leaves the cell, then the next plane.
                auto exitAlong = [&](VI cellA, float gs, int a) {
                    const VF vgs = hn::Set(df, gs);
                    const VF lo = hn::Div(hn::ConvertTo(df, cellA), vgs);
                    const VF hi = hn::Div(hn::ConvertTo(df, hn::Add(cellA, oneI)), vgs);
                    const VF d = ld(kD + a);
                    return hn::Div(hn::Sub(hn::IfThenElse(hn::Ge(d, zero), hi, lo), ld(kO + a)), d);
                };
                const VF tc = hn::Min(
                    hn::Min(exitAlong(cx, c.gridScale.x, 0), exitAlong(cy, c.gridScale.y, 1)),
                    exitAlong(cz, c.gridScale.z, 2));
                const VF so = ld(kSo), sd = ld(kSd);
                const VF kc = hn::Ceil(hn::Sub(
                    hn::Div(hn::Sub(hn::MulAdd(tc, sd, so), hn::Set(df, c.c0)), hn::Set(df, c.dc)),
                    ld(kJ)));
                const VI kNew = hn::Max(hn::Add(k, oneI), hn::ConvertTo(di, kc));
                k = hn::IfThenElse(hn::RebindMask(di, empty), kNew, k);
                take = hn::AndNot(empty, live);
                if (hn::AllFalse(df, take)) continue;
            }
        }
        const VF v = sv.linear(hn::MulAdd(t, dX, oX), hn::MulAdd(t, dY, oY), hn::MulAdd(t, dZ, oZ));
        if (guard % 2 == 0) {
            const VF ta = hn::MulAdd(hn::Set(df, float(kPrefetchSteps)), dt, t);
            sv.prefetch(hn::MulAdd(ta, dX, oX), hn::MulAdd(ta, dY, oY), hn::MulAdd(ta, dZ, oZ));
        }
        const VI step = hn::IfThenElseZero(hn::RebindMask(di, take), oneI);
        taken = hn::Add(taken, step);
        k = hn::Add(k, step);
        if constexpr (kMode == Mode::Composite) {
            VF u = hn::MulAdd(v, vScale, vOffset);
            u = hn::Mul(hn::Min(hn::Max(u, zero), one), lutMax);
            const VI i = hn::Min(hn::ConvertTo(di, u), lutLast);
            const VF wt = hn::Sub(u, hn::ConvertTo(df, i));
            const VI ia = hn::Add(aOff, hn::Mul(i, aStride));
            const VF a0 = hn::GatherIndex(df, alphaBase, ia);
            const VF a1 = hn::GatherIndex(df, alphaBase, hn::Add(ia, aStride));
            const VF al = hn::IfThenElseZero(take, hn::MulAdd(wt, hn::Sub(a1, a0), a0));
            if (hn::AllFalse(df, hn::Gt(al, zero))) continue;
            VF red, green, blue;
            if (c.rgb) {
                // Packed colours (packRgb): 2 gathers, each channel's bits cut out of both.
                const VU w0 = hn::GatherIndex(du, c.rgb, i);
                const VU w1 = hn::GatherIndex(du, c.rgb, hn::Add(i, oneI));
                auto channel = [&](auto shift, int bits) {
                    constexpr int kShift = decltype(shift)::value;
                    const VU mask = hn::Set(du, (1u << bits) - 1);
                    const VF scale = hn::Set(df, 1.0f / float((1u << bits) - 1));
                    const VF e0 = hn::ConvertTo(
                        df, hn::BitCast(di, hn::And(hn::ShiftRight<kShift>(w0), mask)));
                    const VF e1 = hn::ConvertTo(
                        df, hn::BitCast(di, hn::And(hn::ShiftRight<kShift>(w1), mask)));
                    return hn::Mul(hn::MulAdd(wt, hn::Sub(e1, e0), e0), scale);
                };
                red = channel(std::integral_constant<int, 0>(), kRgbBits[0]);
                green = channel(std::integral_constant<int, kRgbBits[0]>(), kRgbBits[1]);
                blue =
                    channel(std::integral_constant<int, kRgbBits[0] + kRgbBits[1]>(), kRgbBits[2]);
            } else {
                const VI i4 = hn::ShiftLeft<2>(i);
                auto channel = [&](int ch) {
                    const VI ic = hn::Add(i4, hn::Set(di, ch));
                    const VF e0 = hn::GatherIndex(df, lutF, ic);
                    const VF e1 = hn::GatherIndex(df, lutF, hn::Add(ic, four));
                    return hn::MulAdd(wt, hn::Sub(e1, e0), e0);
                };
                red = channel(0);
                green = channel(1);
                blue = channel(2);
            }
            const VF tr = hn::Sub(one, accA);
            accR = hn::MulAdd(tr, hn::Mul(red, al), accR);
            accG = hn::MulAdd(tr, hn::Mul(green, al), accG);
            accB = hn::MulAdd(tr, hn::Mul(blue, al), accB);
            accA = hn::MulAdd(tr, al, accA);
            live = hn::AndNot(hn::Ge(accA, opaque), live);
        } else {
            vMax = hn::IfThenElse(take, hn::Max(vMax, v), vMax);
        }
    }
    HWY_ALIGN float res[4][kMax];
    HWY_ALIGN int32_t resTaken[kMax];
    hn::Store(accR, df, res[0]);
    hn::Store(accG, df, res[1]);
    hn::Store(accB, df, res[2]);
    hn::Store(kMode == Mode::Mip ? vMax : accA, df, res[3]);
    hn::Store(taken, di, resTaken);
    for (int l = 0; l < count; ++l) {
        if (!iLive[l]) continue;
        RayState& r = out[l];
        r.taken = uint64_t(resTaken[l]);
        if constexpr (kMode == Mode::Mip) {
            r.vMax = res[3][l];
        } else {
            r.acc = glm::vec4(res[0][l], res[1][l], res[2][l], res[3][l]);
        }
        finishRay<kMode>(c, r);
    }
}

/// Samples per ray between turns: the rays of a block march through the same depth range one
/// after the other, so the voxels one ray brought into the cache serve its neighbours.
constexpr int kSegment = 32;

template <class T, Mode kMode>
uint64_t drawBlockT(const RayContext& c, const T* data, size_t bytes, int nx, int ny, int nz,
                    int bx, int by, FloatImage& target) {
    const Texels<T> vol{data, nx, ny, nz, size_t(nx), size_t(nx) * size_t(ny)};
    const SimdVolume<T> sv(vol, bytes);
    const int x1 = std::min(bx + kBlock, target.width), y1 = std::min(by + kBlock, target.height);
    const int bw = x1 - bx, count = bw * (y1 - by);
    RayState rays[kBlock * kBlock];
    int active[kBlock * kBlock];
    int live = 0;
    if constexpr (kMode != Mode::Iso) {
        // Packets of N neighbouring rays (marchPacket); rays without a step table (pow() per
        // sample) go to the loop along each ray below.
        const int n = int(hn::Lanes(DF()));
        constexpr size_t kMax = hn::MaxLanes(DF());
        Ray lanes[kMax];
        bool alone[kMax];
        for (int p = 0; p < count; p += n) {
            const int m = std::min(n, count - p);
            for (int l = 0; l < m; ++l) {
                const int px = bx + (p + l) % bw, py = by + (p + l) / bw;
                lanes[l] = makeRay(c, float(px) + 0.5f, float(py) + 0.5f);
                if (c.s.jitter)
                    lanes[l].jitter = rayJitter(px + c.s.jitterOrigin.x, py + c.s.jitterOrigin.y);
            }
            marchPacket<T, kMode>(c, sv, lanes, m, rays + p, alone);
            for (int l = 0; l < m; ++l)
                if (alone[l]) {
                    startRay<kMode>(c, lanes[l], rays[p + l]);
                    active[live++] = p + l;
                }
        }
    } else {
        for (int i = 0; i < count; ++i) {
            const int px = bx + i % bw, py = by + i / bw;
            Ray ray = makeRay(c, float(px) + 0.5f, float(py) + 0.5f);
            if (c.s.jitter)
                ray.jitter = rayJitter(px + c.s.jitterOrigin.x, py + c.s.jitterOrigin.y);
            startRay<kMode>(c, ray, rays[i]);
            if (rays[i].active) active[live++] = i;
        }
    }
    while (live > 0) {
        int still = 0;
        for (int a = 0; a < live; ++a) {
            RayState& r = rays[active[a]];
            marchRay<T, kMode>(c, vol, sv, r, kSegment);
            if (r.active) active[still++] = active[a];
        }
        live = still;
    }
    uint64_t samples = 0;
    for (int i = 0; i < count; ++i) {
        const int px = bx + i % bw, py = by + i / bw;
        const int row = target.height - 1 - py;  // py counts from the bottom; images go top-down
        const glm::vec4 src = rays[i].acc;
        samples += rays[i].taken;
        float* dst = &target.rgba[(size_t(row) * size_t(target.width) + size_t(px)) * 4];
        const float keep = 1.0f - src.a;
        for (int ch = 0; ch < 4; ++ch) dst[ch] = src[ch] + keep * dst[ch];
    }
    return samples;
}

uint64_t DrawBlockSimd(const RayContext& c, const SimdBlock& b, FloatImage& target) {
    auto run = [&]<class T>(const T* data) {
        switch (c.s.mode) {
            case Mode::Composite:
                return drawBlockT<T, Mode::Composite>(c, data, b.bytes, b.nx, b.ny, b.nz, b.bx,
                                                      b.by, target);
            case Mode::Mip:
                return drawBlockT<T, Mode::Mip>(c, data, b.bytes, b.nx, b.ny, b.nz, b.bx, b.by,
                                                target);
            case Mode::Iso:
                break;
        }
        return drawBlockT<T, Mode::Iso>(c, data, b.bytes, b.nx, b.ny, b.nz, b.bx, b.by, target);
    };
    return b.type == SampleType::UInt8 ? run(static_cast<const uint8_t*>(b.data))
                                       : run(static_cast<const uint16_t*>(b.data));
}

int64_t CompiledTarget() {
    return HWY_TARGET;
}

}  // namespace voxwall::render::cpu::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace voxwall::render::cpu {

HWY_EXPORT(DrawBlockSimd);
HWY_EXPORT(CompiledTarget);

uint64_t drawBlockSimd(const RayContext& c, const SimdBlock& b, FloatImage& target) {
    return HWY_DYNAMIC_DISPATCH(DrawBlockSimd)(c, b, target);
}

std::string simdTargetName() {
    return hwy::TargetName(HWY_DYNAMIC_DISPATCH(CompiledTarget)());
}

}  // namespace voxwall::render::cpu
#endif
