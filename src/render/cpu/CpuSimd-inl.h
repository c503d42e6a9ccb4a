// CpuSimd-inl.h — Highway helpers the CPU ray caster's grey loop (CpuRayCasterSimd.cpp) and its
// colour loop (CpuRayCasterSimdColour.cpp) share; included once per target after highway.h
// (Highway's -inl.h convention: the guard toggles with HWY_TARGET_TOGGLE).
#if defined(VOXWALL_RENDER_CPU_SIMD_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef VOXWALL_RENDER_CPU_SIMD_INL_H_
#undef VOXWALL_RENDER_CPU_SIMD_INL_H_
#else
#define VOXWALL_RENDER_CPU_SIMD_INL_H_
#endif

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include <hwy/highway.h>

#include "CpuRayCasterKernel.h"

HWY_BEFORE_NAMESPACE();
namespace voxwall::render::cpu::HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using VU = hn::Vec<DU>;
using Mask = hn::Mask<DF>;

/// ConvertTo(DI, v) for v known to lie in int32's range (clamped coordinates, LUT positions): one
/// cvttps2dq on x86, where Highway 1.0.3's ConvertTo adds four instructions that saturate values
/// out of range (the block loop converts 7-10 vectors a step).
HWY_INLINE VI truncateInRange(VF v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
    return VI{_mm512_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && HWY_TARGET == HWY_AVX2
    return VI{_mm256_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && HWY_TARGET != HWY_SCALAR && HWY_TARGET != HWY_EMU128
    return VI{_mm_cvttps_epi32(v.raw)};
#else
    return hn::ConvertTo(DI(), v);
#endif
}

/// Products across lanes, for compositing N consecutive samples of one ray at once.
struct LaneShifts {
    /// Lane shifts for prefix products: lane i takes lane i - 2^s (kShifts steps cover N).
    static constexpr int kShifts = 5;
    using Shift = decltype(hn::SetTableIndices(DF(), static_cast<const int32_t*>(nullptr)));
    Shift shift[kShifts];

    LaneShifts() {
        const DF df;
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
};

/// Front-to-back "over" of the samples of one ray in lanes 0..m-1 (opacities al, 0 where a
/// sample adds nothing) onto a ray whose transmittance so far is tIn: the weights T_i al_i (T_i
/// the transmittance before sample i, a prefix product of 1 - al) and the transmittance after
/// each sample. The sequential loop's sums, in log2(N) steps.
struct OverWeights {
    VF weight, after;
};
HWY_INLINE OverWeights overWeights(const LaneShifts& ls, float tIn, VF al) {
    const DF df;
    const VF t = hn::Set(df, tIn);
    const VF after = hn::Mul(t, ls.prefixProduct(hn::Sub(hn::Set(df, 1.0f), al)));
    const VF before = hn::IfThenElse(hn::FirstN(df, 1), t, ls.shiftOne(after));
    return {hn::Mul(before, al), after};
}

/// One colour component of packed LUT words (packRgb): bits kShift.. of entries i (w0) and
/// i + 1 (w1), lerped by wt, in [0, 1].
template <int kShift, int kBits>
HWY_INLINE VF lutComponent(VU w0, VU w1, VF wt) {
    const DF df;
    const DI di;
    const DU du;
    const VU mask = hn::Set(du, (1u << kBits) - 1);
    const VF e0 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<kShift>(w0), mask)));
    const VF e1 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<kShift>(w1), mask)));
    return hn::Mul(hn::MulAdd(wt, hn::Sub(e1, e0), e0),
                   hn::Set(df, 1.0f / float((1u << kBits) - 1)));
}

/// The 64-bit words[i] of each lane, split into their low and high 32-bit halves (two gathers of
/// half the lanes each).
HWY_INLINE void gatherWordHalves(const uint64_t* words, VI i, VU& lo, VU& hi) {
    const DU du;
#if HWY_TARGET == HWY_SCALAR
    const uint64_t w = words[hn::GetLane(i)];
    lo = hn::Set(du, uint32_t(w));
    hi = hn::Set(du, uint32_t(w >> 32));
#else
    const hn::Half<DI> dih;
    const hn::Repartition<int64_t, DI> di64;
    const hn::Repartition<uint64_t, DU> du64;
    const auto gLo =
        hn::BitCast(du, hn::GatherIndex(du64, words, hn::PromoteTo(di64, hn::LowerHalf(dih, i))));
    const auto gHi =
        hn::BitCast(du, hn::GatherIndex(du64, words, hn::PromoteTo(di64, hn::UpperHalf(dih, i))));
    lo = hn::ConcatEven(du, gHi, gLo);
    hi = hn::ConcatOdd(du, gHi, gLo);
#endif
}

/// The LUT's colour at entry i + wt from its packed words (packRgb: entries i and i + 1 in one
/// 64-bit word, two gathers of half the lanes each).
HWY_INLINE void lutColours(const uint64_t* rgb, VI i, VF wt, VF& red, VF& green, VF& blue) {
    VU w0, w1;  // the low halves (entry i), the high (i + 1)
    gatherWordHalves(rgb, i, w0, w1);
    red = lutComponent<0, kRgbBits[0]>(w0, w1, wt);
    green = lutComponent<kRgbBits[0], kRgbBits[1]>(w0, w1, wt);
    blue = lutComponent<kRgbBits[0] + kRgbBits[1], kRgbBits[2]>(w0, w1, wt);
}

/// The LUT position of LUT coordinates u (GL's linear read: entry i, weight wt towards i + 1).
HWY_INLINE void lutPosition(VF u, VI& i, VF& wt) {
    const DF df;
    u = hn::Mul(hn::Min(hn::Max(u, hn::Zero(df)), hn::Set(df, 1.0f)), hn::Set(df, float(kLut - 1)));
    i = hn::Min(truncateInRange(u), hn::Set(DI(), kLut - 2));
    wt = hn::Sub(u, hn::ConvertTo(df, i));
}

/// The value at weight wt of fp16 alpha pairs w (packAlphaPairs' words).
HWY_INLINE VF alphaOfPairs(VU w, VF wt) {
    const DF df;
    const hn::Rebind<uint16_t, DU> du16;
    const hn::Rebind<hwy::float16_t, DF> df16;
    const VF a0 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, w)));
    const VF a1 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, hn::ShiftRight<16>(w))));
    return hn::MulAdd(wt, hn::Sub(a1, a0), a0);
}

/// An alpha table's value at entry i + wt from its fp16 pairs (packAlphaPairs: both entries in
/// one gather).
HWY_INLINE VF lutAlpha(const uint32_t* pairs, VI i, VF wt) {
    return alphaOfPairs(hn::GatherIndex(DU(), pairs, i), wt);
}

/// The alpha and the shade at entry i + wt from packAlphaShade's words: one 64-bit read a lane
/// at word i (entries i and i + 1; two gathers of half the lanes each).
HWY_INLINE VF lutAlphaShade(const uint32_t* words, VI i, VF wt, VF& shade) {
    const DF df;
    const DI di;
    const DU du;
    VU w0, w1;  // entry i's words, entry i + 1's
#if HWY_TARGET == HWY_SCALAR
    const int at = hn::GetLane(i);
    w0 = hn::Set(du, words[at]);
    w1 = hn::Set(du, words[at + 1]);
#else
    const hn::Half<DI> dih;
    const hn::Repartition<int64_t, DI> di64;
    const hn::Repartition<uint64_t, DU> du64;
    const uint64_t* b64 = reinterpret_cast<const uint64_t*>(words);  // (byte offsets: unaligned)
    const auto gLo = hn::BitCast(
        du,
        hn::GatherOffset(du64, b64, hn::ShiftLeft<2>(hn::PromoteTo(di64, hn::LowerHalf(dih, i)))));
    const auto gHi = hn::BitCast(
        du,
        hn::GatherOffset(du64, b64, hn::ShiftLeft<2>(hn::PromoteTo(di64, hn::UpperHalf(dih, i)))));
    w0 = hn::ConcatEven(du, gHi, gLo);
    w1 = hn::ConcatOdd(du, gHi, gLo);
#endif
    const hn::Rebind<uint16_t, DU> du16;
    const hn::Rebind<hwy::float16_t, DF> df16;
    const VF a0 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, w0)));
    const VF a1 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, w1)));
    const VF s0 = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<16>(w0)));
    const VF s1 = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<16>(w1)));
    shade = hn::Mul(hn::MulAdd(wt, hn::Sub(s1, s0), s0), hn::Set(df, 1.0f / 65535.0f));
    return hn::MulAdd(wt, hn::Sub(a1, a0), a0);
}

/// The alpha at entry i + wt and the colour of its half entry from packAlphaRgb's words: one
/// 64-bit read a lane (two gathers of half the lanes each); rgb[c] only for the components of
/// `used` (bit c: red, green, blue), the others left as they are.
HWY_INLINE VF lutAlphaRgb(const uint64_t* words, VI i, VF wt, uint32_t used, VF* rgb) {
    const DF df;
    const DI di;
    const DU du;
    const VI j = hn::Add(
        hn::ShiftLeft<1>(i),
        hn::IfThenElseZero(hn::RebindMask(di, hn::Ge(wt, hn::Set(df, 0.5f))), hn::Set(di, 1)));
    VU pairs, colour;
    gatherWordHalves(words, j, pairs, colour);
    for (int ch = 0, shift = 0; ch < 3; shift += kRgbBits[ch], ++ch) {
        if (!(used & (1u << ch))) continue;
        const VU mask = hn::Set(du, (1u << kRgbBits[ch]) - 1);
        rgb[ch] = hn::Mul(
            hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRightSame(colour, shift), mask))),
            hn::Set(df, 1.0f / float((1u << kRgbBits[ch]) - 1)));
    }
    return alphaOfPairs(pairs, wt);
}

/// The empty-space map (c.dist, emptyAt in CpuRayCasterKernel.h) read for N lanes at once, each
/// on a ray of its own. Per ray it takes, per axis a: d[a] = texD, e[a] = kCellEdge / texD and
/// nO[a] = -texO / texD plus a thousandth of a step (rayLeapTerms).
struct CellLeap {
    const uint32_t* dist;  ///< the map's bytes, read 4 at a byte offset
    VF cellInv, gx, gy;

    explicit CellLeap(const RayContext& c)
        : dist(reinterpret_cast<const uint32_t*>(c.dist)),
          cellInv(hn::Set(DF(), kCellInv)),
          gx(hn::Set(DF(), float(c.gridSize.x))),
          gy(hn::Set(DF(), float(c.gridSize.y))) {}

    /// At clamped texel points (x, y, z): tExit where each lane's ray leaves the cube of cells
    /// like the one there (cubeExit); returns the lanes whose cell is empty (they may leap to
    /// tExit). In float: cell coordinates and the grid's cell count are below 2^24.
    HWY_INLINE Mask at(VF x, VF y, VF z, const VF* d, const VF* e, const VF* nO, VF& tExit) const {
        const DF df;
        const DI di;
        const DU du;
        const VF c[3] = {hn::Floor(hn::Mul(x, cellInv)), hn::Floor(hn::Mul(y, cellInv)),
                         hn::Floor(hn::Mul(z, cellInv))};
        const VI cell = truncateInRange(hn::MulAdd(hn::MulAdd(c[2], gy, c[1]), gx, c[0]));
        const VI dv =
            hn::BitCast(di, hn::And(hn::GatherOffset(du, dist, cell), hn::Set(du, 0xffu)));
        // D or R: the cells within - 1 are alike; the cube's faces along an axis are at cells
        // ca - (D - 1) and ca + D, in t: face * edge / texD - texO / texD.
        const VF hiOff = hn::ConvertTo(df, hn::And(dv, hn::Set(di, 0x7f)));
        const VF loOff = hn::Sub(hiOff, hn::Set(df, 1.0f));
        VF t = hn::Set(df, 1e30f);
        for (int a = 0; a < 3; ++a) {
            const VF face = hn::IfThenElse(hn::Ge(d[a], hn::Zero(df)), hn::Add(c[a], hiOff),
                                           hn::Sub(c[a], loOff));
            t = hn::Min(t, hn::MulAdd(face, e[a], nO[a]));
        }
        tExit = t;
        return hn::RebindMask(df, hn::Lt(dv, hn::Set(di, 0x80)));
    }

    /// The first plane after ray parameter t (t = t0 + k dt, iDt = 1 / dt), at most kEnd + 1.
    HWY_INLINE static VF planeAfter(VF t, VF t0, VF iDt, VI kEnd) {
        const DF df;
        return hn::Min(hn::Ceil(hn::Mul(hn::Sub(t, t0), iDt)),
                       hn::ConvertTo(df, hn::Add(kEnd, hn::Set(DI(), 1))));
    }
};

/// The rays of a screen block (up to kBlock x kBlock pixels from (bx, by), row by row), set up
/// N pixels of a row at a time in float (makeRay, castRay's planes, rayJitter) in the layout the
/// lanes load them from: per ray its texel origin and direction, the t of its planes (plane k at
/// t0 + k dt, k from k[i] to kEnd[i]; kEnd[i] < k[i]: no sample), CellLeap's terms and its step
/// between planes in volume units (Ray::step).
struct BlockRays {
    static constexpr size_t kMax = hn::MaxLanes(DF());
    static constexpr int kRays = kBlock * kBlock;
    /// kEX..: a cell edge over texD (t per cell along the axis); kNX..: -texO / texD plus a
    /// thousandth of a step.
    enum { kOX, kOY, kOZ, kDX, kDY, kDZ, kT0, kDt, kEX, kEY, kEZ, kIDt, kNX, kNY, kNZ, kLen, kF };
    HWY_ALIGN float f[kF][kRays + kMax];  ///< rows of bw < N rays: unaligned stores run over
    HWY_ALIGN int32_t k[kRays + kMax], kEnd[kRays + kMax];
    int count = 0;

    void plan(const RayContext& c, int bx, int by, int bw, int bh) {
        const DF df;
        const DI di;
        const DU du;
        const int n = int(hn::Lanes(df));
        count = bw * bh;
        const glm::dmat4& m = c.s.clipToObject;
        auto setF = [&](double v) { return hn::Set(df, float(v)); };
        const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
        const VF tiny = hn::Set(df, 1e-9f);
        const VF c0 = hn::Set(df, c.c0), dc = hn::Set(df, c.dc), invDc = hn::Set(df, 1.0f / c.dc);
        const VF pnX = hn::Set(df, c.planeNormal.x), pnY = hn::Set(df, c.planeNormal.y),
                 pnZ = hn::Set(df, c.planeNormal.z);
        const VI last = hn::Set(di, 65535);
        for (int row = 0; row < bh; ++row) {
            const int py = by + row;
            const double ndcY = (py + 0.5) / c.s.height * 2.0 - 1.0;
            VF base[4], m0[4], m2[4];
            for (int a = 0; a < 4; ++a) {
                base[a] = setF(m[1][a] * ndcY + m[3][a]);
                m0[a] = setF(m[0][a]);
                m2[a] = setF(m[2][a]);
            }
            for (int x0 = 0; x0 < bw; x0 += n) {
                const VI px = hn::Add(hn::Set(di, bx + x0), hn::Iota(di, 0));
                const VF ndcX = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(df, px), hn::Set(df, 0.5f)),
                                                hn::Set(df, float(2.0 / c.s.width))),
                                        one);
                VF a[4], b[4];
                for (int q = 0; q < 4; ++q) {
                    const VF xy = hn::MulAdd(m0[q], ndcX, base[q]);
                    a[q] = hn::Sub(xy, m2[q]);
                    b[q] = hn::Add(xy, m2[q]);
                }
                const VF wa = hn::Div(one, a[3]), wb = hn::Div(one, b[3]);
                VF o[3], d[3], tIn = zero, tOut = one;
                for (int q = 0; q < 3; ++q) {
                    o[q] = hn::Mul(a[q], wa);
                    d[q] = hn::Sub(hn::Mul(b[q], wb), o[q]);
                    d[q] = hn::IfThenElse(hn::Lt(hn::Abs(d[q]), tiny), tiny, d[q]);
                    const VF inv = hn::Div(one, d[q]);
                    const VF t0 = hn::Mul(hn::Sub(hn::Set(df, c.boxMin[q]), o[q]), inv);
                    const VF t1 = hn::Mul(hn::Sub(hn::Set(df, c.boxMax[q]), o[q]), inv);
                    tIn = hn::Max(tIn, hn::Min(t0, t1));
                    tOut = hn::Min(tOut, hn::Max(t0, t1));
                }
                VF j = zero;
                if (c.s.jitter) {  // rayJitter (Sampling.h), N pixels at once
                    VU h = hn::BitCast(du, hn::Add(px, hn::Set(di, c.s.jitterOrigin.x)));
                    h = hn::Or(h, hn::Set(du, uint32_t(py + c.s.jitterOrigin.y) << 16));
                    h = hn::Xor(h, hn::Set(du, 0x9e3779b9u));
                    h = hn::Xor(h, hn::ShiftRight<16>(h));
                    h = hn::Mul(h, hn::Set(du, 0x7feb352du));
                    h = hn::Xor(h, hn::ShiftRight<15>(h));
                    h = hn::Mul(h, hn::Set(du, 0x846ca68bu));
                    h = hn::Xor(h, hn::ShiftRight<16>(h));
                    j = hn::Mul(hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<8>(h))),
                                hn::Set(df, 1.0f / 16777216.0f));
                }
                const VF so = hn::MulAdd(pnZ, o[2], hn::MulAdd(pnY, o[1], hn::Mul(pnX, o[0])));
                const VF sd = hn::MulAdd(pnZ, d[2], hn::MulAdd(pnY, d[1], hn::Mul(pnX, d[0])));
                const VF kIn =
                    hn::Ceil(hn::Sub(hn::Mul(hn::Sub(hn::MulAdd(tIn, sd, so), c0), invDc), j));
                const VF kOut =
                    hn::Floor(hn::Sub(hn::Mul(hn::Sub(hn::MulAdd(tOut, sd, so), c0), invDc), j));
                // Rays that miss the box, or have no plane inside it, take no sample.
                const auto marches = hn::And(hn::Lt(tIn, tOut), hn::Le(kIn, kOut));
                const VI kFirst = hn::ConvertTo(di, hn::IfThenElseZero(marches, kIn));
                const VI kLast =
                    hn::IfThenElse(hn::RebindMask(di, marches),
                                   hn::Min(hn::ConvertTo(di, hn::IfThenElseZero(marches, kOut)),
                                           hn::Add(kFirst, last)),
                                   hn::Set(di, -1));
                VF len2 = zero;  // Ray::step
                for (int ax = 0; ax < 3; ++ax) {
                    const VF w = hn::Mul(d[ax], hn::Set(df, c.worldScale[ax]));
                    len2 = hn::MulAdd(w, w, len2);
                }
                const int i = row * bw + x0;
                const VF dtK = hn::Div(dc, sd);
                hn::StoreU(hn::Div(hn::Mul(dc, hn::Sqrt(len2)), sd), df, &f[kLen][i]);
                for (int ax = 0; ax < 3; ++ax) {
                    const VF texA = hn::Set(df, c.texA[ax]);
                    const VF texO = hn::MulAdd(o[ax], texA, hn::Set(df, c.texB[ax]));
                    const VF texD = hn::Mul(d[ax], texA);
                    const VF inv = hn::Div(one, texD);
                    hn::StoreU(texO, df, &f[kOX + ax][i]);
                    hn::StoreU(texD, df, &f[kDX + ax][i]);
                    hn::StoreU(hn::Mul(hn::Set(df, float(kCellEdge)), inv), df, &f[kEX + ax][i]);
                    hn::StoreU(hn::NegMulAdd(texO, inv, hn::Mul(dtK, hn::Set(df, 1e-3f))), df,
                               &f[kNX + ax][i]);
                }
                // t of plane k: (c0 + (k + j) dc - so) / sd = t0 + k dt.
                hn::StoreU(hn::Div(hn::Sub(hn::MulAdd(j, dc, c0), so), sd), df, &f[kT0][i]);
                hn::StoreU(dtK, df, &f[kDt][i]);
                hn::StoreU(hn::Mul(sd, invDc), df, &f[kIDt][i]);
                hn::StoreU(kFirst, di, &k[i]);
                hn::StoreU(kLast, di, &kEnd[i]);
            }
        }
    }
};

}  // namespace voxwall::render::cpu::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // VOXWALL_RENDER_CPU_SIMD_INL_H_
