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

/// The LUT's colour at entry i + wt from its packed words (packRgb: entries i and i + 1 in one
/// 64-bit word, two gathers of half the lanes each).
HWY_INLINE void lutColours(const uint64_t* rgb, VI i, VF wt, VF& red, VF& green, VF& blue) {
    const DU du;
    VU w0, w1;  // the low halves (entry i), the high (i + 1)
#if HWY_TARGET == HWY_SCALAR
    const uint64_t pair = rgb[hn::GetLane(i)];
    w0 = hn::Set(du, uint32_t(pair));
    w1 = hn::Set(du, uint32_t(pair >> 32));
#else
    const hn::Half<DI> dih;
    const hn::Repartition<int64_t, DI> di64;
    const hn::Repartition<uint64_t, DU> du64;
    const auto gLo =
        hn::BitCast(du, hn::GatherIndex(du64, rgb, hn::PromoteTo(di64, hn::LowerHalf(dih, i))));
    const auto gHi =
        hn::BitCast(du, hn::GatherIndex(du64, rgb, hn::PromoteTo(di64, hn::UpperHalf(dih, i))));
    w0 = hn::ConcatEven(du, gHi, gLo);
    w1 = hn::ConcatOdd(du, gHi, gLo);
#endif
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

/// An alpha table's value at entry i + wt from its fp16 pairs (packAlphaPairs: both entries in
/// one gather).
HWY_INLINE VF lutAlpha(const uint32_t* pairs, VI i, VF wt) {
    const DF df;
    const DU du;
    const VU w = hn::GatherIndex(du, pairs, i);
    const hn::Rebind<uint16_t, DU> du16;
    const hn::Rebind<hwy::float16_t, DF> df16;
    const VF a0 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, w)));
    const VF a1 = hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, hn::ShiftRight<16>(w))));
    return hn::MulAdd(wt, hn::Sub(a1, a0), a0);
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

}  // namespace voxwall::render::cpu::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // VOXWALL_RENDER_CPU_SIMD_INL_H_
