// CpuRayCasterSimd.cpp — the CPU ray caster's loops vectorised with Google Highway (N = the
// lanes of the widest target the CPU has, chosen at run time through HWY_DYNAMIC_DISPATCH),
// straight from the uint8/uint16 level data:
//
// - BlockMarch (composite, MIP): the rays of a 16 x 16 pixel block (set up N at a time by
//   BlockRays, CpuSimd-inl.h), one lane per ray; each turn every live lane takes its own ray's
//   next scalar step (castRay, CpuRayCasterKernel.h: a sample on its next plane or a leap over
//   empty cells, CellMap.h, read by CellLeap), and the composite is the scalar loop's, lane by
//   lane. A lane whose ray ends takes the block's next ray. Software-pipelined:
//   a step's positions and voxel gathers are issued before the previous step's LUT lookups and
//   composite. Voxels are prefetched a few steps ahead (rays along z go from slice to slice,
//   beyond the hardware prefetcher's reach).
// - marchRay (iso; rays that need a pow() per sample): one ray at a time, N consecutive samples
//   of it together; the composite over them is a transmittance prefix product across lanes.
//
// Reads: one 32-bit gather at voxel (x0, y, z) holds both x0 and x0 + 1 (x0 is kept <= nx - 2, the
// fraction then 1 at the last voxel), so a trilinear sample is 4 gathers, not 8, and fewer where
// a lane still holds a plane's rows from its last sample (linearHeld). uint8 reads near the end
// of the data are shifted back so no gather passes the last byte.
#include <type_traits>

#include "CpuRayCasterKernel.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "CpuRayCasterSimd.cpp"
#include <hwy/cache_control.h>
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
// After highway.h (per-target: clang-format must not sort it above foreach_target.h).
#include <hwy/contrib/math/math-inl.h>  // NOLINT
#include "CpuSimd-inl.h"                // NOLINT

HWY_BEFORE_NAMESPACE();
namespace voxwall::render::cpu::HWY_NAMESPACE {

/// The level data as Highway reads it: byte strides and the last safe gather offset.
template <class T>
struct SimdVolume : LaneShifts {
    const uint32_t* base;    ///< the samples, read 4 bytes at a byte offset
    VF maxX, maxY, maxZ;     ///< n - 1 (clamp to edge)
    VI lastX, lastY, lastZ;  ///< n - 2 (x0 <= n - 2, so x0 + 1 is always in the volume)
    VI sy, sz;               ///< byte strides of y and z
    VI maxOffset;            ///< bytes - 4: the last offset a 4-byte read may start at
    VU mask;                 ///< one sample's bits
    VU pairBytes;  ///< uint8: a byte shuffle putting bytes 0 and 1 of each word in 16 bits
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
        sy = hn::Set(di, int32_t(v.sy * sizeof(T)));
        sz = hn::Set(di, int32_t(v.sz * sizeof(T)));
        maxOffset = hn::Set(di, int32_t(bytes - 4));
        mask = hn::Set(DU(), sizeof(T) == 1 ? 0xffu : 0xffffu);
        // Byte 4j of the 16-byte block to bits 0-7 of word j, byte 4j + 1 to bits 16-23, the
        // others 0 (indices with the top bit set).
        const VU j = hn::And(hn::Iota(DU(), 0u), hn::Set(DU(), 3u));
        pairBytes = hn::Add(hn::Set(DU(), 0x80018000u), hn::Mul(j, hn::Set(DU(), 0x40004u)));
    }

    /// The samples at byte offset `off` and the next one along x. kLastRow: the read may be in
    /// the volume's last row (y0 + 1, z0 + 1), where 4 bytes of uint8 data can pass the end; the
    /// other rows have a row after them.
    template <bool kLastRow>
    HWY_INLINE VU word(VI off) const {
        const DU du;
        if constexpr (sizeof(T) == 1 && kLastRow) {
            // A 4-byte read at the last voxels would pass the end: read earlier and shift.
            const VI safe = hn::Min(off, maxOffset);
            const VU w = hn::GatherOffset(du, base, safe);
            return w >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(off, safe)));
        } else {
            return hn::GatherOffset(du, base, off);  // x0 <= nx - 2: both are in the data
        }
    }
    /// The two samples of a word: at x0 and x0 + 1.
    HWY_INLINE void unpack(VU w, VF& lo, VF& hi) const {
        const DF df;
        const DI di;
        constexpr int kBits = 8 * int(sizeof(T));
        lo = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, mask)));
        hi = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<kBits>(w), mask)));
    }

    /// The words a lane read last (rows y0, y0 + 1 of planes z0 and z0 + 1 at x0) and where:
    /// along a ray that crosses planes of constant z, the next sample often reads the same
    /// words, or the upper plane's as its lower one (z0 + 1) or the other way round (z0 - 1).
    /// Where is the byte offset of (x0, y0, z0): offsets are one to one with the voxels a
    /// sample starts from (x0 <= nx - 2 ...), so same offset + sz is (x0, y0, z0 + 1).
    struct Rows {
        VI off;                 ///< -1: nothing held (-1 and -1 +- sz are no sample's offset)
        VU lo0, lo1, up0, up1;  ///< (y0, z0), (y0 + 1, z0), (y0, z0 + 1), (y0 + 1, z0 + 1)
    };
    HWY_INLINE void forget(Rows& r) const {
        r.off = hn::Set(DI(), -1);
        r.lo0 = r.lo1 = r.up0 = r.up1 = hn::Zero(DU());
    }

    /// linearClamped() for the lanes of `act`, gathering a plane's rows only where some lane of
    /// act does not hold them in `rows` (which then holds this sample's words).
    template <class M>
    HWY_INLINE VF linearHeld(VF x, VF y, VF z, M act, Rows& rows) const {
        const DI di;
        const Corner k = corner(x, y, z);
        const auto actI = hn::RebindMask(di, act);
        const auto same = hn::Eq(k.off, rows.off);
        const auto upOne = hn::Eq(k.off, hn::Add(rows.off, sz));    // lower = old upper
        const auto downOne = hn::Eq(k.off, hn::Sub(rows.off, sz));  // upper = old lower
        const auto upI = hn::RebindMask(DU(), upOne), downI = hn::RebindMask(DU(), downOne);
        VU lo0 = hn::IfThenElse(upI, rows.up0, rows.lo0);
        VU lo1 = hn::IfThenElse(upI, rows.up1, rows.lo1);
        VU up0 = hn::IfThenElse(downI, rows.lo0, rows.up0);
        VU up1 = hn::IfThenElse(downI, rows.lo1, rows.up1);
        auto loHeld = hn::Or(same, upOne), upHeld = hn::Or(same, downOne);
        if (!hn::AllFalse(di, hn::AndNot(loHeld, actI))) {
            lo0 = word<false>(k.off);
            lo1 = word<false>(hn::Add(k.off, sy));
            loHeld = hn::Eq(k.off, k.off);
        }
        if (!hn::AllFalse(di, hn::AndNot(upHeld, actI))) {
            const VI offUp = hn::Add(k.off, sz);
            up0 = word<false>(offUp);
            up1 = word<true>(hn::Add(offUp, sy));
            upHeld = hn::Eq(k.off, k.off);
        }
        rows = {hn::IfThenElse(hn::And(loHeld, upHeld), k.off, hn::Set(di, -1)), lo0, lo1, up0,
                up1};
        return trilinear(k, lo0, lo1, up0, up1);
    }

    /// Asks the cache for the voxels around every lane's (x, y, z), where its ray will sample a
    /// few steps on: rays along z step from slice to slice, 100 kB apart, which the hardware
    /// prefetcher does not follow. (Asking once per cache line, skipping a lane whose line is
    /// the lane before's, was 4% slower: a second ask for a line is cheaper than the test.)
    HWY_INLINE void prefetch(VF x, VF y, VF z) const {
        const DF df;
        const DI di;
        clamp(x, y, z);
        const VI off = corner(x, y, z).off;  // (the fractions go unused: the compiler drops them)
        HWY_ALIGN int32_t o[hn::MaxLanes(DF())];
        hn::Store(off, di, o);
        const char* b = reinterpret_cast<const char*>(base);
        const int32_t dy = hn::GetLane(sy);
        for (size_t l = 0; l < hn::Lanes(df); ++l) {
            hwy::Prefetch(b + o[l]);
            hwy::Prefetch(b + o[l] + dy);
        }
    }

    /// The byte offset of voxel (x0, y0, z0).
    HWY_INLINE VI offset(VI x0, VI y0, VI z0) const {
        const VI x = sizeof(T) == 1 ? x0 : hn::ShiftLeft<1>(x0);  // x0 * sx without a multiply
        return hn::Add(hn::Add(x, hn::Mul(y0, sy)), hn::Mul(z0, sz));
    }

    /// GL's clamp to edge of texel coordinates (x, y, z).
    HWY_INLINE void clamp(VF& x, VF& y, VF& z) const {
        const VF zero = hn::Zero(DF());
        x = hn::Min(hn::Max(x, zero), maxX);
        y = hn::Min(hn::Max(y, zero), maxY);
        z = hn::Min(hn::Max(z, zero), maxZ);
    }

    /// Trilinear samples at texel coordinates (x, y, z), GL's clamp to edge.
    HWY_INLINE VF linear(VF x, VF y, VF z) const {
        clamp(x, y, z);
        return linearClamped(x, y, z);
    }

    /// The voxel a clamped coordinate's sample starts from (x0 <= nx - 2 and so on) and the
    /// fractions towards the next.
    struct Corner {
        VI x0, y0, z0, off;  ///< off: byte offset of (x0, y0, z0)
        VF fx, fy, fz;
    };
    HWY_INLINE Corner corner(VF x, VF y, VF z) const {
        const DF df;
        Corner k;
        k.x0 = hn::Min(truncateInRange(x), lastX);
        k.y0 = hn::Min(truncateInRange(y), lastY);
        k.z0 = hn::Min(truncateInRange(z), lastZ);
        k.fx = hn::Sub(x, hn::ConvertTo(df, k.x0));
        k.fy = hn::Sub(y, hn::ConvertTo(df, k.y0));
        k.fz = hn::Sub(z, hn::ConvertTo(df, k.z0));
        k.off = offset(k.x0, k.y0, k.z0);
        return k;
    }
    /// The trilinear sample from the words of rows (y0, z0), (y0 + 1, z0), (y0, z0 + 1) and
    /// (y0 + 1, z0 + 1).
    HWY_INLINE VF trilinear(const Corner& k, VU lo0, VU lo1, VU up0, VU up1) const {
#if HWY_TARGET != HWY_SCALAR
        if constexpr (sizeof(T) == 1) {
            const DF df;
            // uint8: along x in integers, a byte shuffle and a multiply-add of 16-bit pairs per
            // row (3 instructions, not 7): b0 (2^14 - q) + b1 q with q = fx 2^14 rounded (the
            // weight's error 2^-15: 0.008 of a sample value at most, GL's filter has 8 bits).
            const DI di;
            const hn::Repartition<int16_t, DI> d16;
            const hn::Repartition<uint8_t, DU> d8;
            const VI q =
                truncateInRange(hn::MulAdd(k.fx, hn::Set(df, 16384.0f), hn::Set(df, 0.5f)));
            const auto wx =
                hn::BitCast(d16, hn::Add(hn::Sub(hn::ShiftLeft<16>(q), q), hn::Set(di, 16384)));
            auto alongX = [&](VU w) {
                const auto pair = hn::BitCast(
                    d16, hn::TableLookupBytesOr0(hn::BitCast(d8, w), hn::BitCast(d8, pairBytes)));
                VI odd = hn::Zero(di);
                const VI even = hn::ReorderWidenMulAccumulate(di, pair, wx, hn::Zero(di), odd);
                return hn::ConvertTo(df, hn::RearrangeToOddPlusEven(even, odd));
            };
            const VF c00 = alongX(lo0), c10 = alongX(lo1), c01 = alongX(up0), c11 = alongX(up1);
            const VF c0 = hn::MulAdd(k.fy, hn::Sub(c10, c00), c00);
            const VF c1 = hn::MulAdd(k.fy, hn::Sub(c11, c01), c01);
            return hn::Mul(hn::MulAdd(k.fz, hn::Sub(c1, c0), c0), hn::Set(df, 1.0f / 16384.0f));
        }
#endif
        VF a, b;
        unpack(lo0, a, b);
        const VF c00 = hn::MulAdd(k.fx, hn::Sub(b, a), a);
        unpack(lo1, a, b);
        const VF c10 = hn::MulAdd(k.fx, hn::Sub(b, a), a);
        unpack(up0, a, b);
        const VF c01 = hn::MulAdd(k.fx, hn::Sub(b, a), a);
        unpack(up1, a, b);
        const VF c11 = hn::MulAdd(k.fx, hn::Sub(b, a), a);
        const VF c0 = hn::MulAdd(k.fy, hn::Sub(c10, c00), c00);
        const VF c1 = hn::MulAdd(k.fy, hn::Sub(c11, c01), c01);
        return hn::MulAdd(k.fz, hn::Sub(c1, c0), c0);
    }

    /// linear() at coordinates clamp() has clamped.
    HWY_INLINE VF linearClamped(VF x, VF y, VF z) const {
        const Corner k = corner(x, y, z);
        const VI up = hn::Add(k.off, sz);
        return trilinear(k, word<false>(k.off), word<false>(hn::Add(k.off, sy)), word<false>(up),
                         word<true>(hn::Add(up, sy)));
    }
};

/// One ray of a block between segments: castRay's locals (CpuRayCasterKernel.h).
struct RayState {
    glm::vec3 o, d, texO, texD;
    float so, sd, j, lenUnits;
    const float* alphaTable;
    bool corrected, active;
    int k, kEnd, guard;
    glm::vec4 acc;
    float tPrev, vPrev, vMax, tLeave;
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
    r.tPrev = -1;
    r.vPrev = 0;
    r.vMax = 0;
    r.tLeave = -1e30f;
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
            const float t = (c.c0 + (float(r.k) + j) * c.dc - so) / sd;
            if (c.dist && t >= r.tLeave &&
                emptyAt(c, r.texO, r.texD, t, {vol.nx, vol.ny, vol.nz}, r.tLeave)) {
                // The scalar loop's leap, checked once per packet at its first sample.
                r.k = std::max(r.k + 1, int(std::ceil((so + r.tLeave * sd - c.c0) / c.dc - j)));
                r.tPrev = -1;
                ++r.guard;
                ++spent;
                continue;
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
            const VI i = hn::Min(truncateInRange(u), lutLast);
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
                    const OverWeights ow = overWeights(sv, 1.0f - r.acc.a, al);
                    const VF after = ow.after;
                    VF wgt = ow.weight;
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
                        const float ac = correctAlpha(a, r.lenUnits);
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
                const float th = isoCrossing(r.tPrev, r.vPrev, th0, raw, c.isoRaw);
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

/// How far ahead of a packet's samples marchBlock prefetches, in steps (one every other step).
constexpr int kPrefetchSteps = 8;

/// castRay (CpuRayCasterKernel.h) for the rays of a block, N at a time, one lane per ray: each
/// turn every live lane takes its ray's next scalar step (a sample, or a leap over empty cells),
/// so a gather reads N neighbouring rays' voxels, and the composite is the scalar loop's, lane
/// by lane. A lane whose ray ends takes the block's next ray (once a quarter of the lanes are
/// free), so the lanes stay busy however the rays' lengths differ. Composite and MIP.
template <class T, Mode kMode>
struct BlockMarch {
    static constexpr size_t kMax = hn::MaxLanes(DF());
    static constexpr int kF = BlockRays::kF;
    using F = BlockRays;
    const RayContext& c;
    const SimdVolume<T>& sv;
    const BlockRays& br;
    RayState* out;
    const int n;
    // The rays to march, and each one's alpha table (its step table's offset in c.alphaPairs).
    int32_t queue[BlockRays::kRays];
    HWY_ALIGN int32_t rAlpha[BlockRays::kRays + kMax];
    int queued = 0, next = 0;
    // The lanes' state between refills; a lane without a ray has k > kEnd and finite values.
    HWY_ALIGN float lf[kF][kMax], lacc[4][kMax], lLeave[kMax];
    HWY_ALIGN int32_t lk[kMax], lkEnd[kMax], lAlpha[kMax], lTaken[kMax], lLive[kMax];
    int32_t slot[kMax];
    /// The lanes' state while they march: a local of run() that the steps, inlined there, take
    /// by reference, so that it stays in registers (a member would be reloaded after each store
    /// through a float pointer, which may alias a vector).
    struct Lanes {
        VF oX, oY, oZ, dX, dY, dZ, t0, dt, eX, eY, eZ, iDt, nX, nY, nZ, accR, accG, accB, accA,
            tLeave;
        VI k, kEnd, aOff, taken;
        Mask live, seen;  ///< seen: lanes whose last sample was visible (alpha > 0)
        typename SimdVolume<T>::Rows rows;  ///< the voxel rows the lanes read last (linearHeld)
        int fronts = 0;
        // The frame's constants, in registers too.
        CellLeap cl;
        VF vScale, vOffset, opaque;
        bool skip;
        explicit Lanes(const RayContext& c)
            : cl(c),
              vScale(hn::Set(DF(), c.vScale)),
              vOffset(hn::Set(DF(), c.vOffset)),
              opaque(hn::Set(DF(), c.opaque)),
              skip(kMode != Mode::Mip && c.dist) {}
    };

    BlockMarch(const RayContext& ctx, const SimdVolume<T>& v, const BlockRays& rays, RayState* o)
        : c(ctx), sv(v), br(rays), out(o), n(int(hn::Lanes(DF()))) {
        for (int l = 0; l < n; ++l) {
            for (int f = 0; f < kF; ++f) lf[f][l] = f >= F::kDX && f != F::kT0;
            slot[l] = -1;
            lk[l] = 0;
            lkEnd[l] = -1;
            lAlpha[l] = 0;
            lLive[l] = 0;
        }
    }

    /// The rays to march in the queue, each ray's output cleared; alone[i]: ray i needs pow()
    /// per sample (composite without a step table for its step) and is left to the caller.
    void queueRays(bool* alone) {
        const DF df;
        const DI di;
        const bool fromLut = c.s.lutStep > 0;  // the LUT itself is corrected (orthographic)
        const VF binScale = hn::Set(df, float(1.0 / std::log1p(kStepRatio)));
        const VI binLo = hn::Set(di, c.steps.binLo), bins = hn::Set(di, c.steps.count);
        HWY_ALIGN int32_t found[BlockRays::kRays + kMax];
        for (int i = 0; i < br.count; i += n) {
            VI alphaOff = hn::Zero(di);
            VI has = hn::Set(di, 1);
            if (kMode == Mode::Composite && !fromLut) {
                // StepTables::find: the table for this ray's step between planes.
                const VF len = hn::LoadU(df, &br.f[F::kLen][i]);
                const VI bin =
                    hn::Sub(hn::NearestInt(
                                hn::Mul(hn::Log(df, hn::Max(len, hn::Set(df, 1e-30f))), binScale)),
                            binLo);
                const auto ok = hn::And(hn::And(hn::Gt(bin, hn::Set(di, -1)), hn::Lt(bin, bins)),
                                        hn::RebindMask(di, hn::Gt(len, hn::Zero(df))));
                has = hn::IfThenElseZero(ok, has);
                alphaOff = hn::Mul(bin, hn::Set(di, kLut));
            }
            hn::StoreU(alphaOff, di, &rAlpha[i]);
            hn::StoreU(has, di, &found[i]);
        }
        for (int i = 0; i < br.count; ++i) {
            const bool marches = br.k[i] <= br.kEnd[i];
            alone[i] = marches && !found[i];
            out[i].active = false;
            out[i].acc = glm::vec4(0.0f);
            out[i].taken = 0;
            out[i].vMax = 0;
            if (marches && found[i]) queue[queued++] = i;
        }
    }

    /// Hands the lanes whose rays ended to the next rays of the queue (writing the ended rays
    /// out); every lane is in the arrays between the stores and the loads.
    HWY_INLINE void refill(Lanes& s, bool first) {
        const DF df;
        const DI di;
        if (!first) {
            hn::Store(s.k, di, lk);
            hn::Store(s.taken, di, lTaken);
            hn::Store(s.accR, df, lacc[0]);
            hn::Store(s.accG, df, lacc[1]);
            hn::Store(s.accB, df, lacc[2]);
            hn::Store(s.accA, df, lacc[3]);
            hn::Store(s.tLeave, df, lLeave);
            hn::Store(hn::VecFromMask(di, hn::RebindMask(di, s.live)), di, lLive);
        }
        for (int l = 0; l < n; ++l) {
            if (lLive[l]) continue;
            if (slot[l] >= 0) {
                RayState& r = out[slot[l]];
                r.taken = uint64_t(lTaken[l]);
                if constexpr (kMode == Mode::Mip)
                    r.vMax = lacc[3][l];
                else
                    r.acc = glm::vec4(lacc[0][l], lacc[1][l], lacc[2][l], lacc[3][l]);
                finishRay<kMode>(c, r);
                slot[l] = -1;
            }
            lk[l] = 0;
            lkEnd[l] = -1;
            if (next < queued) {
                const int i = queue[next++];
                slot[l] = i;
                for (int f = 0; f < kF; ++f) lf[f][l] = br.f[f][i];
                lk[l] = br.k[i];
                lkEnd[l] = br.kEnd[i];
                lAlpha[l] = rAlpha[i];
                lLive[l] = -1;
            }
            lTaken[l] = 0;
            lacc[0][l] = lacc[1][l] = lacc[2][l] = lacc[3][l] = 0;
            lLeave[l] = -1e30f;
        }
        auto ld = [&](int f) { return hn::Load(df, lf[f]); };
        s.oX = ld(F::kOX), s.oY = ld(F::kOY), s.oZ = ld(F::kOZ);
        s.dX = ld(F::kDX), s.dY = ld(F::kDY), s.dZ = ld(F::kDZ);
        s.t0 = ld(F::kT0), s.dt = ld(F::kDt), s.iDt = ld(F::kIDt);
        s.eX = ld(F::kEX), s.eY = ld(F::kEY), s.eZ = ld(F::kEZ);
        s.nX = ld(F::kNX), s.nY = ld(F::kNY), s.nZ = ld(F::kNZ);
        s.k = hn::Load(di, lk);
        s.kEnd = hn::Load(di, lkEnd);
        s.aOff = hn::Load(di, lAlpha);
        s.taken = hn::Load(di, lTaken);
        s.accR = hn::Load(df, lacc[0]);
        s.accG = hn::Load(df, lacc[1]);
        s.accB = hn::Load(df, lacc[2]);
        s.accA = hn::Load(df, lacc[3]);
        s.tLeave = hn::Load(df, lLeave);
        s.live = hn::RebindMask(df, hn::Ne(hn::Load(di, lLive), hn::Zero(di)));
        sv.forget(s.rows);  // the lanes may hold other rays now
    }

    /// The scalar loop's leap for the lanes of act at t (clamped point x, y, z): the map is read
    /// where a lane has left its last cube (a lane whose last sample was visible reads it only
    /// once it sees through); a lane in an empty cube moves k to the plane before the first one
    /// after it (leapt: some lane did; untouched otherwise). Returns the lanes of act that sample
    /// here.
    HWY_INLINE Mask leap(Lanes& s, Mask act, VF t, VF x, VF y, VF z, bool& leapt) {
        const DF df;
        const DI di;
        const auto need = hn::AndNot(s.seen, hn::And(act, hn::Ge(t, s.tLeave)));
        if (hn::AllFalse(df, need)) return act;
        const VF d[3] = {s.dX, s.dY, s.dZ}, e[3] = {s.eX, s.eY, s.eZ}, nO[3] = {s.nX, s.nY, s.nZ};
        VF tc;
        const Mask empty = hn::And(need, s.cl.at(x, y, z, d, e, nO, tc));
        s.tLeave = hn::IfThenElse(need, tc, s.tLeave);
        if (hn::AllFalse(df, empty)) return act;
        leapt = true;
        const VI oneI = hn::Set(di, 1);
        const VI kNew = hn::Max(hn::Add(s.k, oneI),
                                hn::ConvertTo(di, CellLeap::planeAfter(tc, s.t0, s.iDt, s.kEnd)));
        // (kNew - 1: every lane steps on by one in front(s, ))
        s.k = hn::IfThenElse(hn::RebindMask(di, empty), hn::Sub(kNew, oneI), s.k);
        return hn::AndNot(empty, act);
    }

    /// One step of the lanes in m: each s.live lane of m leaps over empty cells to its next sample
    /// and reads it into v (take: the lanes of m that did), and s.k moves past it; a lane of m
    /// whose ray has no sample left stops being s.live. run() software-pipelines it: the next
    /// step's front(s, ) is issued before this step's composite(s, ), whose gathers it does not
    /// wait for.
    HWY_INLINE void front(Lanes& s, Mask m, VF& v, Mask& take) {
        const DF df;
        const DI di;
        const VI oneI = hn::Set(di, 1);
        for (;;) {
            s.live = hn::AndNot(hn::And(m, hn::RebindMask(df, hn::Gt(s.k, s.kEnd))), s.live);
            const Mask act = hn::And(m, s.live);
            take = act;
            if (hn::AllFalse(df, act)) return;
            const VF t = hn::MulAdd(hn::ConvertTo(df, s.k), s.dt, s.t0);
            VF x = hn::MulAdd(t, s.dX, s.oX), y = hn::MulAdd(t, s.dY, s.oY),
               z = hn::MulAdd(t, s.dZ, s.oZ);
            sv.clamp(x, y, z);
            if (s.skip) {
                bool leapt = false;
                take = leap(s, act, t, x, y, z, leapt);
                if (leapt && hn::AllFalse(df, take)) {
                    s.k = hn::Add(s.k, hn::IfThenElseZero(hn::RebindMask(di, act), oneI));
                    continue;
                }
            }
            v = sv.linearHeld(x, y, z, take, s.rows);
            if (s.fronts++ % 2 == 0) {
                const VF ta = hn::MulAdd(hn::Set(df, float(kPrefetchSteps)), s.dt, t);
                sv.prefetch(hn::MulAdd(ta, s.dX, s.oX), hn::MulAdd(ta, s.dY, s.oY),
                            hn::MulAdd(ta, s.dZ, s.oZ));
            }
            s.k = hn::Add(s.k, hn::IfThenElseZero(hn::RebindMask(di, act), oneI));
            return;
        }
    }

    /// The lanes of take add sample v (a lane that ends here stops being s.live).
    HWY_INLINE void composite(Lanes& s, VF v, Mask take) {
        const DF df;
        const DI di;
        s.taken = hn::Sub(s.taken, hn::VecFromMask(di, hn::RebindMask(di, take)));
        if constexpr (kMode == Mode::Composite) {
            VI i;
            VF wt;
            lutPosition(hn::MulAdd(v, s.vScale, s.vOffset), i, wt);
            // Both alpha entries in one gather. A ray marches here only with a table: the
            // corrected LUT's pairs or its step table's (CpuRayCaster sets alphaPairs and rgb
            // whenever it composites; rays without a table are left to marchRay).
            const VF al = hn::IfThenElseZero(take, lutAlpha(c.alphaPairs, hn::Add(s.aOff, i), wt));
            const Mask visible = hn::Gt(al, hn::Zero(df));
            s.seen = hn::Or(hn::AndNot(take, s.seen), visible);
            if (hn::AllFalse(df, visible)) return;
            VF red, green, blue;
            lutColours(c.rgb, i, wt, red, green, blue);
            const VF tr = hn::Sub(hn::Set(df, 1.0f), s.accA);
            s.accR = hn::MulAdd(tr, hn::Mul(red, al), s.accR);
            s.accG = hn::MulAdd(tr, hn::Mul(green, al), s.accG);
            s.accB = hn::MulAdd(tr, hn::Mul(blue, al), s.accB);
            s.accA = hn::MulAdd(tr, al, s.accA);
            s.live = hn::AndNot(hn::Ge(s.accA, s.opaque), s.live);
        } else {
            s.accA = hn::IfThenElse(take, hn::Max(s.accA, v), s.accA);  // MIP: the maximum so far
        }
    }

    /// Marches every queued ray; writes out[i] (acc, s.taken; active false) for each.
    void run() {
        const DF df;
        if (queued == 0) return;
        const int refillAt = std::max(1, n / 4);
        Lanes s(c);
        s.live = s.seen = hn::FirstN(df, 0);
        sv.forget(s.rows);
        refill(s, true);
        const Mask none = hn::FirstN(df, 0);
        VF vA = hn::Zero(df), vB = vA, vN = vA;
        Mask takeA = none, takeB = none, takeN = none;
        front(s, s.live, vA, takeA);
        for (;;) {
            front(s, s.live, vB, takeB);
            composite(s, vA, takeA);
            takeB = hn::And(takeB, s.live);
            const int alive = int(hn::CountTrue(df, s.live));
            if (alive == 0 || (next < queued && n - alive >= refillAt)) {
                const Mask before = s.live;
                refill(s, false);
                if (hn::AllFalse(df, s.live)) break;
                const Mask fresh = hn::AndNot(before, s.live);
                s.seen = hn::AndNot(fresh, s.seen);
                front(s, fresh, vN, takeN);
                vB = hn::IfThenElse(fresh, vN, vB);
                takeB = hn::Or(hn::AndNot(fresh, takeB), takeN);
            }
            vA = vB;
            takeA = takeB;
        }
    }
};

/// The rays of block (bx, by) (bw x bh pixels) through BlockMarch: out[i] for each; alone[i]:
/// ray i needs pow() per sample and is left to the caller.
template <class T, Mode kMode>
void marchBlock(const RayContext& c, const SimdVolume<T>& sv, int bx, int by, int bw, int bh,
                RayState* out, bool* alone) {
    BlockRays rays;
    rays.plan(c, bx, by, bw, bh);
    BlockMarch<T, kMode> bm(c, sv, rays, out);
    bm.queueRays(alone);
    bm.run();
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
        // Lanes of N rays (marchBlock); rays without a step table (pow() per sample) go to the
        // loop along each ray below.
        bool alone[kBlock * kBlock];
        marchBlock<T, kMode>(c, sv, bx, by, bw, y1 - by, rays, alone);
        for (int i = 0; i < count; ++i)
            if (alone[i]) {
                const int px = bx + i % bw, py = by + i / bw;
                Ray ray = makeRay(c, float(px) + 0.5f, float(py) + 0.5f);
                if (c.s.jitter)
                    ray.jitter = rayJitter(px + c.s.jitterOrigin.x, py + c.s.jitterOrigin.y);
                startRay<kMode>(c, ray, rays[i]);
                active[live++] = i;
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
        samples += rays[i].taken;
        blendOver(target, px, py, rays[i].acc);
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
