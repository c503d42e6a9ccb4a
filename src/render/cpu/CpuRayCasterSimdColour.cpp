// CpuRayCasterSimdColour.cpp — the colour ray caster (CpuRayCasterColour.cpp) vectorised with
// Google Highway, one build per x86 target chosen at run time (HWY_DYNAMIC_DISPATCH): one ray at
// a time, N consecutive samples of it together (N the target's float lanes), composited over
// each other at once with a transmittance prefix product across the lanes.
//
// Reads: the C interleaved channels of a voxel are read as 32-bit words, each word of the 8
// corners of a trilinear sample one gather: rgb and rgba uint8 take one gather per corner for
// all their channels, uint16 one per two channels, C channels of uint8 one per four. A word
// holding no visible channel is not read, and the trilinear filter runs per channel read, in
// float. Empty space is leapt as in the grey loop (CellMap, per-channel ranges), a packet ending
// where the ray leaves the cube of visible cells it started in, so the samples taken are those
// of the scalar loop with skipping.
#include "CpuRayCasterColour.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "CpuRayCasterSimdColour.cpp"
#include <hwy/cache_control.h>
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
// After highway.h (per-target: clang-format must not sort them above foreach_target.h).
#include <hwy/contrib/math/math-inl.h>  // NOLINT
#include "CpuSimd-inl.h"                // NOLINT

HWY_BEFORE_NAMESPACE();
namespace voxwall::render::cpu::HWY_NAMESPACE {

/// The level's interleaved channels as Highway reads them: byte strides, clamp bounds, words.
template <class T>
struct ChannelVolume : LaneShifts {
    const uint32_t* base;
    int words;  ///< 32-bit words that hold a voxel's C channels
    static constexpr int kPerWord = 4 / int(sizeof(T));
    static constexpr int kBits = 8 * int(sizeof(T));
    bool shortLast;          ///< the last word passes the voxel (C * sizeof(T) % 4 != 0)
    VF maxX, maxY, maxZ;     ///< n - 1 (clamp to edge)
    VI lastX, lastY, lastZ;  ///< n - 2 (x0 <= n - 2: x0 + 1 is in the volume)
    VI sx, sy, sz;           ///< byte strides
    VI maxOffset;            ///< bytes - 4: the last offset a 4-byte read may start at
    VU mask;
#if HWY_TARGET != HWY_SCALAR
    /// samplePairs: lane i of half h is sample h N / 2 + i / 2 (a float table index)
    Shift spread[2];
    /// samplePairs: the byte shuffles of a pair word to 16-bit pairs of channels 0, 1 and 2, 3
    hn::Vec<hn::Repartition<uint8_t, DU>> pairBytes[2];
    hn::Vec<hn::Repartition<int64_t, DI>> maxOffset8;  ///< bytes - 8
    bool pairEnd;    ///< a pair is 6 bytes (rgb uint8): the last one's 8-byte read passes the end
    bool shortWide;  ///< sampleWide: a voxel is under 8 bytes (its 8-byte read passes it)
    bool six;        ///< sampleWide: a voxel is 3 channels of uint16 (sampleSix)
#endif

    ChannelVolume(const void* data, size_t bytes, int nx, int ny, int nz, int channels) {
        const DF df;
        const DI di;
        base = static_cast<const uint32_t*>(data);
        const int vb = channels * int(sizeof(T));
        words = (vb + 3) / 4;
        shortLast = vb % 4 != 0;
        maxX = hn::Set(df, float(nx - 1));
        maxY = hn::Set(df, float(ny - 1));
        maxZ = hn::Set(df, float(nz - 1));
        lastX = hn::Set(di, nx - 2);
        lastY = hn::Set(di, ny - 2);
        lastZ = hn::Set(di, nz - 2);
        sx = hn::Set(di, vb);
        sy = hn::Set(di, vb * nx);
        sz = hn::Set(di, int32_t(int64_t(vb) * nx * ny));
        maxOffset = hn::Set(di, int32_t(bytes - 4));
        mask = hn::Set(DU(), sizeof(T) == 1 ? 0xffu : 0xffffu);
#if HWY_TARGET != HWY_SCALAR
        const int n = int(hn::Lanes(df));
        HWY_ALIGN int32_t idx[hn::MaxLanes(DF())];
        for (int h = 0; h < 2; ++h) {
            for (int i = 0; i < n; ++i) idx[i] = h * n / 2 + i / 2;
            spread[h] = hn::SetTableIndices(df, idx);
        }
        const hn::Repartition<uint8_t, DU> d8;
        HWY_ALIGN uint8_t bytesIdx[hn::MaxLanes(hn::Repartition<uint8_t, DU>())];
        for (int p = 0; p < 2; ++p) {
            for (size_t j = 0; j < hn::Lanes(d8); ++j) {
                const int inBlock = int(j % 16), lane = inBlock / 4, m = inBlock % 4;
                const int at = (lane >= 2 ? 8 : 0) + 2 * p + lane % 2 + (m == 2 ? vb : 0);
                bytesIdx[j] = m % 2 ? 0x80 : uint8_t(at);
            }
            pairBytes[p] = hn::Load(d8, bytesIdx);
        }
        maxOffset8 = hn::Set(hn::Repartition<int64_t, DI>(), int64_t(bytes) - 8);
        pairEnd = vb == 3;
        shortWide = vb < 8;
        six = vb == 6 && sizeof(T) == 2;
#endif
    }

    /// A sample's 8 corners (byte offsets, corner i = dx + 2 dy + 4 dz) and its fractions.
    struct Corners {
        VI off[8];
        VF fx, fy, fz;
    };
    HWY_INLINE Corners corners(VF x, VF y, VF z) const {
        const DF df;
        const VF zero = hn::Zero(df);
        x = hn::Min(hn::Max(x, zero), maxX);  // GL's clamp to edge
        y = hn::Min(hn::Max(y, zero), maxY);
        z = hn::Min(hn::Max(z, zero), maxZ);
        const VI x0 = hn::Min(truncateInRange(x), lastX), y0 = hn::Min(truncateInRange(y), lastY),
                 z0 = hn::Min(truncateInRange(z), lastZ);
        Corners k;
        k.fx = hn::Sub(x, hn::ConvertTo(df, x0));
        k.fy = hn::Sub(y, hn::ConvertTo(df, y0));
        k.fz = hn::Sub(z, hn::ConvertTo(df, z0));
        k.off[0] = hn::Add(hn::Add(hn::Mul(x0, sx), hn::Mul(y0, sy)), hn::Mul(z0, sz));
        k.off[1] = hn::Add(k.off[0], sx);
        k.off[2] = hn::Add(k.off[0], sy);
        k.off[3] = hn::Add(k.off[2], sx);
        for (int i = 0; i < 4; ++i) k.off[4 + i] = hn::Add(k.off[i], sz);
        return k;
    }

#if HWY_TARGET != HWY_SCALAR
    using D64 = hn::Repartition<uint64_t, DU>;
    using V64 = hn::Vec<D64>;
#else
    using V64 = uint64_t;  // (no 64-bit reads: one lane reads every corner)
#endif
    /// The 64-bit reads a lane made for its last sample, per plane (z0, z0 + 1) kPer of them
    /// (samplePairs: rows y0, y0 + 1; sampleWide: corners x0.., y0..), each as two halves of
    /// the lanes, and where: off is the byte offset of the sample's (x0, y0, z0), one to one
    /// with the voxels a sample starts from (x0 <= nx - 2 ...), so off + sz is (x0, y0, z0 + 1).
    /// Along a ray the next sample often reads the same words, or the upper plane's as its
    /// lower one (z0 + 1) or the other way round (z0 - 1): the grey loop's linearHeld.
    template <int kPer>
    struct Held {
        VI off;  ///< -1: nothing held (-1 and -1 +- sz are no sample's offset)
        V64 g[2][kPer][2];
        Held() : off(hn::Set(DI(), -1)) {
            for (auto& plane : g)
                for (auto& item : plane) {
#if HWY_TARGET != HWY_SCALAR
                    item[0] = item[1] = hn::Zero(D64());
#else
                    item[0] = item[1] = 0;
#endif
                }
        }
    };

#if HWY_TARGET != HWY_SCALAR

    /// A 32-bit lane mask as the masks of its two halves' 64-bit lanes.
    HWY_INLINE static void halves(hn::Mask<DI> m, hn::Mask<D64>* out) {
        const DI di;
        const hn::Half<DI> dih;
        const hn::Repartition<int64_t, DI> di64;
        const VI v = hn::VecFromMask(di, m);
        out[0] = hn::RebindMask(D64(), hn::MaskFromVec(hn::PromoteTo(di64, hn::LowerHalf(dih, v))));
        out[1] = hn::RebindMask(D64(), hn::MaskFromVec(hn::PromoteTo(di64, hn::UpperHalf(dih, v))));
    }

    /// The 64-bit reads of the corners k for the lanes of `act` into h, read by
    /// read(plane, item, half, m, need, src) only for a plane that some lane of act does not
    /// hold. The items of kWords (bit i: item i) are 32-bit reads of all lanes, kept in half 0
    /// and read once (half 0, the lanes of need).
    template <int kPer, uint32_t kWords = 0, class Read>
    HWY_INLINE void hold(const Corners& k, Mask act, Held<kPer>& h, Read&& read) const {
        const DI di;
        const auto actI = hn::RebindMask(di, act);
        const VI off = k.off[0];
        const auto same = hn::Eq(off, h.off);
        const auto upOne = hn::Eq(off, hn::Add(h.off, sz));    // lower = old upper
        const auto downOne = hn::Eq(off, hn::Sub(h.off, sz));  // upper = old lower
        hn::Mask<D64> up[2], down[2];
        halves(upOne, up);
        halves(downOne, down);
        for (int i = 0; i < kPer; ++i) {
            if (kWords & (1u << i)) {
                const VI lo = hn::BitCast(di, h.g[0][i][0]), hi = hn::BitCast(di, h.g[1][i][0]);
                h.g[0][i][0] = hn::BitCast(D64(), hn::IfThenElse(upOne, hi, lo));
                h.g[1][i][0] = hn::BitCast(D64(), hn::IfThenElse(downOne, lo, hi));
                continue;
            }
            for (int half = 0; half < 2; ++half) {
                const V64 lo = h.g[0][i][half], hi = h.g[1][i][half];
                h.g[0][i][half] = hn::IfThenElse(up[half], hi, lo);
                h.g[1][i][half] = hn::IfThenElse(down[half], lo, hi);
            }
        }
        // A plane is read only for the lanes of act that do not hold it (with jittered rays the
        // lanes step to the next plane on different steps).
        hn::Mask<DI> held[2] = {hn::Or(same, upOne), hn::Or(same, downOne)};  // lower, upper
        for (int p = 0; p < 2; ++p) {
            const auto need = hn::AndNot(held[p], actI);
            if (hn::AllFalse(di, need)) continue;
            hn::Mask<D64> m[2];
            halves(need, m);
            for (int i = 0; i < kPer; ++i)
                for (int half = 0; half < ((kWords & (1u << i)) ? 1 : 2); ++half)
                    h.g[p][i][half] = read(p, i, half, m[half], need, h.g[p][i][half]);
            held[p] = hn::Or(held[p], actI);
        }
        h.off = hn::IfThenElse(hn::And(held[0], held[1]), off, hn::Set(di, -1));
    }

    /// The 64-bit reads at the byte offsets of half `half` of off for the lanes of m (src
    /// elsewhere); kSafe: a read may pass the end of the data (read earlier and shift).
    template <bool kSafe>
    HWY_INLINE V64 read64(VI off, int half, hn::Mask<D64> m, V64 src) const {
        const hn::Half<DI> dih;
        const hn::Repartition<int64_t, DI> di64;
        const D64 du64;
        const uint64_t* b64 = reinterpret_cast<const uint64_t*>(base);
        auto o64 =
            hn::PromoteTo(di64, half == 0 ? hn::LowerHalf(dih, off) : hn::UpperHalf(dih, off));
        V64 shift = hn::Zero(du64);
        if constexpr (kSafe) {
            const auto safe = hn::Min(o64, maxOffset8);
            shift = hn::IfThenElseZero(m, hn::BitCast(du64, hn::ShiftLeft<3>(hn::Sub(o64, safe))));
            o64 = safe;
        }
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
        // A masked gather: the lanes outside m are not read (Highway 1.0 has none).
        const V64 g{_mm512_mask_i64gather_epi64(src.raw, m.raw, o64.raw, b64, 1)};
#else
        const V64 g = hn::IfThenElse(m, hn::GatherOffset(du64, b64, o64), src);
#endif
        return kSafe ? V64(g >> shift) : g;
    }
#endif

    /// Word w of the corners at `off`. kSafe: the read may be the last voxel's last word, which
    /// can pass the end of the data: read earlier and shift.
    template <bool kSafe>
    HWY_INLINE VU word(VI off, int w) const {
        const DU du;
        const VI at = hn::Add(off, hn::Set(DI(), 4 * w));
        if constexpr (kSafe) {
            const VI safe = hn::Min(at, maxOffset);
            const VU v = hn::GatherOffset(du, base, safe);
            return v >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(at, safe)));
        } else {
            return hn::GatherOffset(du, base, at);
        }
    }

    /// The trilinear value of the channel at bit `bit` of the corners' words g.
    HWY_INLINE VF trilinear(const Corners& k, const VU* g, int bit) const {
        const DF df;
        const DI di;
        VF e[8];
        // (the top channel of a word needs no mask, the lowest no shift)
        for (int i = 0; i < 8; ++i) {
            const VU w = bit == 0 ? g[i] : hn::ShiftRightSame(g[i], bit);
            e[i] = hn::ConvertTo(df, hn::BitCast(di, bit + kBits == 32 ? w : hn::And(w, mask)));
        }
        const VF c00 = hn::MulAdd(k.fx, hn::Sub(e[1], e[0]), e[0]);
        const VF c10 = hn::MulAdd(k.fx, hn::Sub(e[3], e[2]), e[2]);
        const VF c01 = hn::MulAdd(k.fx, hn::Sub(e[5], e[4]), e[4]);
        const VF c11 = hn::MulAdd(k.fx, hn::Sub(e[7], e[6]), e[6]);
        const VF c0 = hn::MulAdd(k.fy, hn::Sub(c10, c00), c00);
        const VF c1 = hn::MulAdd(k.fy, hn::Sub(c11, c01), c01);
        return hn::MulAdd(k.fz, hn::Sub(c1, c0), c0);
    }

    /// Asks the cache for the voxels of rows y0 and y0 + 1 around every lane's (x, y, z), where
    /// its ray samples a few steps on (the grey loop's prefetch: rays along z step from slice
    /// to slice, which the hardware prefetcher does not follow).
    HWY_INLINE void prefetch(VF x, VF y, VF z) const {
        const DF df;
        HWY_ALIGN int32_t o[hn::MaxLanes(DF())];
        hn::Store(corners(x, y, z).off[0], DI(), o);
        const char* b = reinterpret_cast<const char*>(base);
        const int32_t dy = hn::GetLane(sy);
        for (size_t l = 0; l < hn::Lanes(df); ++l) {
            hwy::Prefetch(b + o[l]);
            hwy::Prefetch(b + o[l] + dy);
        }
    }

#if HWY_TARGET != HWY_SCALAR
    /// Rgb / rgba uint8 (a voxel of 3 or 4 bytes): channels 0..3 at texel coordinates
    /// (x, y, z), into v[0..3] (rgb: v[3] unused), for the lanes of act (the others get
    /// values of no use). Each row's corners x0 and x0 + 1 are one 64-bit read (4 rows, two
    /// gathers of half the lanes each: 8 gathers of N / 2 lanes, where sample() takes 8 of N;
    /// none for a plane every lane of act holds in h), and the filter along x runs in 16-bit
    /// integers, a multiply-add of a byte pair per channel (SimdVolume::trilinear's, 14-bit
    /// weights), two channels a vector.
    HWY_INLINE void samplePairs(VF x, VF y, VF z, Mask act, Held<2>& h, VF* v) const {
        const DF df;
        const DI di;
        const hn::Repartition<int16_t, DI> d16;
        const hn::Repartition<uint8_t, DU> d8;
        const Corners k = corners(x, y, z);
        hold(k, act, h, [&](int plane, int row, int half, hn::Mask<D64> m, hn::Mask<DI>, V64 src) {
            // Row 3 (y0 + 1, z0 + 1) of rgb: the last voxels' 8-byte read passes the end by 2.
            const VI off = k.off[4 * plane + 2 * row];
            return plane == 1 && row == 1 && pairEnd ? read64<true>(off, half, m, src)
                                                     : read64<false>(off, half, m, src);
        });
        const VI q = truncateInRange(hn::MulAdd(k.fx, hn::Set(df, 16384.0f), hn::Set(df, 0.5f)));
        const VI wx = hn::Add(hn::Sub(hn::ShiftLeft<16>(q), q), hn::Set(di, 16384));
        // Half h's 32-bit lane i is channel 2 (i % 2) (+ 1) of its sample h N / 2 + i / 2.
        const VI wxH[2] = {hn::BitCast(di, hn::TableLookupLanes(hn::BitCast(df, wx), spread[0])),
                           hn::BitCast(di, hn::TableLookupLanes(hn::BitCast(df, wx), spread[1]))};
        VF rows[4][2][2];  // [row][half][pair: RG, BA], along x, 16384 x the value
        for (int r = 0; r < 4; ++r)
            for (int hf = 0; hf < 2; ++hf) {
                const V64 g = h.g[r / 2][r % 2][hf];
                for (int p = 0; p < 2; ++p) {
                    const auto pair =
                        hn::BitCast(d16, hn::TableLookupBytesOr0(hn::BitCast(d8, g), pairBytes[p]));
                    VI odd = hn::Zero(di);
                    const VI even = hn::ReorderWidenMulAccumulate(
                        di, pair, hn::BitCast(d16, wxH[hf]), hn::Zero(di), odd);
                    rows[r][hf][p] = hn::ConvertTo(df, hn::RearrangeToOddPlusEven(even, odd));
                }
            }
        VF out[2][2];
        for (int hf = 0; hf < 2; ++hf) {
            const VF fy = hn::TableLookupLanes(k.fy, spread[hf]);
            const VF fz = hn::TableLookupLanes(k.fz, spread[hf]);
            for (int p = 0; p < 2; ++p) {
                const VF c0 =
                    hn::MulAdd(fy, hn::Sub(rows[1][hf][p], rows[0][hf][p]), rows[0][hf][p]);
                const VF c1 =
                    hn::MulAdd(fy, hn::Sub(rows[3][hf][p], rows[2][hf][p]), rows[2][hf][p]);
                out[hf][p] = hn::MulAdd(fz, hn::Sub(c1, c0), c0);
            }
        }
        const VF unit = hn::Set(df, 1.0f / 16384.0f);
        v[0] = hn::Mul(hn::ConcatEven(df, out[1][0], out[0][0]), unit);
        v[1] = hn::Mul(hn::ConcatOdd(df, out[1][0], out[0][0]), unit);
        v[2] = hn::Mul(hn::ConcatEven(df, out[1][1], out[0][1]), unit);
        v[3] = hn::Mul(hn::ConcatOdd(df, out[1][1], out[0][1]), unit);
    }
#endif

#if HWY_TARGET != HWY_SCALAR
    /// sample() for voxels of 5 to 8 bytes (3 or 4 channels of uint16, up to 8 of uint8) for the
    /// lanes of act: each corner's two words are one 64-bit read (two gathers of half the lanes
    /// each: 16 gathers of N / 2 lanes, where two words a corner take 16 of N; none for a plane
    /// every lane of act holds in h).
    HWY_INLINE void sampleWide(const Corners& k, uint32_t want, Mask act, Held<4>& h, VF* v) const {
        if (six) return sampleSix(k, want, act, h, v);
        const DU du;
        const uint32_t in[2] = {want & ((1u << kPerWord) - 1), want >> kPerWord};
        hold(k, act, h, [&](int plane, int i, int half, hn::Mask<D64> m, hn::Mask<DI>, V64 src) {
            // Only corner 7 can be the last voxel, whose 8-byte read passes the end.
            const VI off = k.off[4 * plane + i];
            return plane == 1 && i == 3 && shortWide ? read64<true>(off, half, m, src)
                                                     : read64<false>(off, half, m, src);
        });
        VU g[2][8];  // [word][corner]
        for (int i = 0; i < 8; ++i) {
            const V64* c = h.g[i / 4][i % 4];
            g[0][i] = hn::ConcatEven(du, hn::BitCast(du, c[1]), hn::BitCast(du, c[0]));
            if (in[1]) g[1][i] = hn::ConcatOdd(du, hn::BitCast(du, c[1]), hn::BitCast(du, c[0]));
        }
        for (int w = 0; w < 2; ++w)
            for (int j = 0; j < kPerWord; ++j)
                if (in[w] & (1u << j)) v[w * kPerWord + j] = trilinear(k, g[w], j * kBits);
    }
#endif

#if HWY_TARGET != HWY_SCALAR
    /// sampleWide for voxels of 6 bytes (3 channels of uint16): a row's corners x0 and x0 + 1
    /// are 12 bytes, one 64-bit read at x0 (its channels and x0 + 1's first) and one 32-bit read
    /// at x0 + 8 (x0 + 1's other two): a plane 4 gathers of N / 2 lanes and 2 of N, where a
    /// 64-bit read a corner takes 8 of N / 2. Held items: per row of the plane (y0, y0 + 1) its
    /// 64-bit reads, then its 32-bit read.
    HWY_INLINE void sampleSix(const Corners& k, uint32_t want, Mask act, Held<4>& h, VF* v) const {
        const DF df;
        const DI di;
        const DU du;
        hold<4, 0b1010u>(
            k, act, h,
            [&](int plane, int item, int half, hn::Mask<D64> m, hn::Mask<DI> need, V64 src) {
                const VI off = k.off[4 * plane + 2 * (item / 2)];
                if (item % 2 == 0) return read64<false>(off, half, m, src);
                return hn::BitCast(
                    D64(), read32(hn::Add(off, hn::Set(di, 8)), need, hn::BitCast(du, src)));
            });
        VF rows[3][4];  // [channel][row: y0 + dy + 2 dz], along x
        for (int r = 0; r < 4; ++r) {
            const V64* q = h.g[r / 2][2 * (r % 2)];
            const VU w0 = hn::ConcatEven(du, hn::BitCast(du, q[1]), hn::BitCast(du, q[0]));
            const VU w1 = hn::ConcatOdd(du, hn::BitCast(du, q[1]), hn::BitCast(du, q[0]));
            const VU d = hn::BitCast(du, h.g[r / 2][2 * (r % 2) + 1][0]);
            // channel: (x0, x0 + 1) = (w0 low, w1 high), (w0 high, d low), (w1 low, d high)
            const VU e[3][2] = {{hn::And(w0, mask), hn::ShiftRight<16>(w1)},
                                {hn::ShiftRight<16>(w0), hn::And(d, mask)},
                                { hn::And(w1, mask),
                                  hn::ShiftRight<16>(d) }};
            for (int ch = 0; ch < 3; ++ch) {
                if (!(want & (1u << ch))) continue;
                const VF a = hn::ConvertTo(df, hn::BitCast(di, e[ch][0]));
                const VF b = hn::ConvertTo(df, hn::BitCast(di, e[ch][1]));
                rows[ch][r] = hn::MulAdd(k.fx, hn::Sub(b, a), a);
            }
        }
        for (int ch = 0; ch < 3; ++ch) {
            if (!(want & (1u << ch))) continue;
            const VF c0 = hn::MulAdd(k.fy, hn::Sub(rows[ch][1], rows[ch][0]), rows[ch][0]);
            const VF c1 = hn::MulAdd(k.fy, hn::Sub(rows[ch][3], rows[ch][2]), rows[ch][2]);
            v[ch] = hn::MulAdd(k.fz, hn::Sub(c1, c0), c0);
        }
    }

    /// The 32-bit reads at byte offsets off for the lanes of m (src elsewhere).
    HWY_INLINE VU read32(VI off, hn::Mask<DI> m, VU src) const {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
        return VU{_mm512_mask_i32gather_epi32(src.raw, m.raw, off.raw, base, 1)};
#else
        return hn::IfThenElse(hn::RebindMask(DU(), m), hn::GatherOffset(DU(), base, off), src);
#endif
    }
#endif

    /// sample() for the lanes of act, keeping what it reads in h where a voxel is 5 to 8 bytes
    /// (sampleWide; other voxels read every corner).
    HWY_INLINE void sampleHeld(VF x, VF y, VF z, uint32_t want, Mask act, Held<4>& h, VF* v) const {
#if HWY_TARGET != HWY_SCALAR
        if (words == 2) return sampleWide(corners(x, y, z), want, act, h, v);
#else
        (void)act, (void)h;
#endif
        sample(x, y, z, want, v);
    }

    /// The channels in `want` (bit c: channel c) at texel coordinates (x, y, z), into v[c].
    HWY_INLINE void sample(VF x, VF y, VF z, uint32_t want, VF* v) const {
        const Corners k = corners(x, y, z);
#if HWY_TARGET != HWY_SCALAR
        if (words == 2) {
            Held<4> h;
            return sampleWide(k, want, hn::FirstN(DF(), hn::Lanes(DF())), h, v);
        }
#endif
        for (int w = 0; w < words; ++w) {
            const uint32_t in = (want >> (w * kPerWord)) & ((1u << kPerWord) - 1);
            if (!in) continue;
            VU g[8];
            for (int i = 0; i < 7; ++i) g[i] = word<false>(k.off[i], w);
            // Only corner (x0 + 1, y0 + 1, z0 + 1) can be the last voxel.
            g[7] = shortLast && w == words - 1 ? word<true>(k.off[7], w) : word<false>(k.off[7], w);
            for (int j = 0; j < kPerWord; ++j)
                if (in & (1u << j)) v[w * kPerWord + j] = trilinear(k, g, j * kBits);
        }
    }
};

/// The packets of one ray: runs of up to N consecutive planes it samples, empty cubes leapt over
/// between them (castRay's leap, CpuRayCasterKernel.h).
struct Packets {
    const RayContext& c;
    March m;
    glm::vec3 texO, texD;
    glm::ivec3 n;
    int kFirst;             // the ray's first plane
    float tLeave = -1e30f;  // the cell map is read again once t reaches it
    int guard = 0;

    Packets(const RayContext& ctx, const Ray& ray, glm::ivec3 dims)
        : c(ctx),
          m(ctx, ray),
          texO(ray.o * ctx.texA + ctx.texB),
          texD(ray.d * ctx.texA),
          n(dims),
          kFirst(m.k) {}

    /// The next packet: its samples' ray parameters in t (lanes 0..count - 1) and count, 0 once
    /// the ray has no sample left. leapt: an empty cube was leapt over since the last packet.
    HWY_INLINE int next(VF& t, bool& leapt) {
        const DF df;
        leapt = false;
        for (;;) {
            if (!(m.k <= m.kEnd && guard < 65536)) return 0;
            if (c.dist) {
                const float t0 = m.t(c, m.k);
                if (t0 >= tLeave && emptyAt(c, texO, texD, t0, n, tLeave)) {
                    m.k = std::max(m.k + 1, m.planeAt(c, tLeave));
                    ++guard;
                    leapt = true;
                    continue;
                }
            }
            int count = std::min({int(hn::Lanes(df)), m.kEnd - m.k + 1, 65536 - guard});
            const VF kf = hn::Add(hn::Set(df, float(m.k)), hn::Iota(df, 0.0f));
            // (c0 + (k + j) dc - so) / sd without a fused multiply-add: the scalar loop's t.
            const VF kdc = hn::Mul(hn::Add(kf, hn::Set(df, m.j)), hn::Set(df, c.dc));
            t = hn::Div(hn::Sub(hn::Add(hn::Set(df, c.c0), kdc), hn::Set(df, m.so)),
                        hn::Set(df, m.sd));
            if (c.dist) {  // end where the ray leaves the visible cube (the map is read again)
                const intptr_t out = hn::FindFirstTrue(
                    df, hn::And(hn::FirstN(df, size_t(count)), hn::Ge(t, hn::Set(df, tLeave))));
                if (out >= 0) count = std::max(int(out), 1);
            }
            return count;
        }
    }
    HWY_INLINE void advance(int used) {
        m.k += used;
        guard += used;
    }
    /// The plane before the packet's first sample, where a leap skipped it (else tPrev as is):
    /// an iso crossing is refined from it as the loop without leaping does. Sets tPrev, returns
    /// whether it did.
    HWY_INLINE bool planeBefore(float& tPrev) const {
        if (!(tPrev < 0 && m.k > kFirst)) return false;
        tPrev = m.t(c, m.k - 1);
        return true;
    }
    /// Prefetches (ChannelVolume::prefetch) where the next packet after t samples.
    template <class V>
    HWY_INLINE void prefetchNext(const V& cv, VF t) const {
        const DF df;
        VF x, y, z;
        at(hn::MulAdd(hn::Set(df, float(hn::Lanes(df)) * c.dc / m.sd), hn::Set(df, 1.0f), t), x, y,
           z);
        cv.prefetch(x, y, z);
    }
    HWY_INLINE void at(VF t, VF& x, VF& y, VF& z) const {
        const DF df;
        x = hn::MulAdd(t, hn::Set(df, texD.x), hn::Set(df, texO.x));
        y = hn::MulAdd(t, hn::Set(df, texD.y), hn::Set(df, texO.y));
        z = hn::MulAdd(t, hn::Set(df, texD.z), hn::Set(df, texO.z));
    }
};

/// correctAlpha (the opacity over lenUnits units) for N samples; 0 where a is 0.
HWY_INLINE VF correctAlphas(VF a, VF lenUnits) {
    const DF df;
    const VF one = hn::Set(df, 1.0f), zero = hn::Zero(df);
    const VF t = hn::Sub(one, a);
    const VF p = hn::Exp(df, hn::Mul(lenUnits, hn::Log(df, hn::Max(t, hn::Set(df, 1e-30f)))));
    const VF al = hn::IfThenElse(hn::Le(t, zero), one, hn::Sub(one, p));
    return hn::IfThenElseZero(hn::Gt(a, zero), al);
}

/// castColour (CpuRayCasterColour.cpp) for Rgb / Rgba, N samples at a time, resumable: step()
/// marches on by a budget of samples (the rays of a block take turns, marchRays).
template <class T, Mode kMode, bool kRgba>
struct ColourRay {
    const ColourFrame& f;
    const Pass& P;
    const RayContext& c;
    const ChannelVolume<T>& cv;
    const Voxels<T>& vol;
    Packets pk;
    glm::vec3 d;
    bool active;
    uint64_t taken = 0;
    glm::vec4 acc{0.0f};
    float best[4] = {0, 0, 0, 0};
    float yMax = 0, tPrev = -1, yPrev = 0;
    bool done = false;  ///< early termination or the iso surface: the ray ends

    ColourRay(const ColourFrame& frame, const ChannelVolume<T>& v, const Voxels<T>& vx,
              const Ray& ray)
        : f(frame),
          P(frame.passes[0]),
          c(P.c),
          cv(v),
          vol(vx),
          pk(c, ray, {vx.nx, vx.ny, vx.nz}),
          d(ray.d),
          active(ray.hits()) {}

    HWY_INLINE VF window(VF raw) const {
        const DF df;
        const VF u = hn::MulAdd(raw, hn::Set(df, f.cw.scale), hn::Set(df, f.cw.offset));
        return hn::Min(hn::Max(u, hn::Zero(df)), hn::Set(df, 1.0f));
    }

    HWY_INLINE void mip(const VF* v, VF y, int count) {
        const DF df;
        const VF yv = hn::IfThenElse(hn::FirstN(df, size_t(count)), y, hn::Set(df, -1.0f));
        const float top = hn::GetLane(hn::MaxOfLanes(df, yv));
        if (!(top > yMax)) return;
        const size_t l = size_t(hn::FindFirstTrue(df, hn::Eq(yv, hn::Set(df, top))));
        for (int ch = 0; ch < (kRgba ? 4 : 3); ++ch) best[ch] = hn::ExtractLane(v[ch], l);
        yMax = top;
    }

    /// Iso: returns the samples used; done at the surface.
    HWY_INLINE int iso(VF t, VF y, int count) {
        const DF df;
        const intptr_t l = hn::FindFirstTrue(
            df, hn::And(hn::FirstN(df, size_t(count)), hn::Ge(y, hn::Set(df, c.isoRaw))));
        done = l >= 0;
        const size_t last = done ? size_t(l) : size_t(count);
        if (last > 0) {
            tPrev = hn::ExtractLane(t, last - 1);
            yPrev = hn::ExtractLane(y, last - 1);
        } else if (done && pk.planeBefore(tPrev)) {
            yPrev = vol.template luminance<true>(pk.texO + tPrev * pk.texD);
        }
        if (!done) return count;
        const float th =
            isoCrossing(tPrev, yPrev, hn::ExtractLane(t, last), hn::ExtractLane(y, last), c.isoRaw);
        acc = colourIsoHit(c, f.cw, vol, pk.texO + th * pk.texD, d);
        return int(l) + 1;
    }

    glm::vec4 colour() const { return acc; }  ///< once done

    /// Marches on by about `budget` samples; false once the ray is done (its colour in acc).
    bool step(int budget) {
        const DF df;
        VF t;
        bool leapt;
        for (int count, spent = 0; spent < budget; spent += count) {
            if (done || (count = pk.next(t, leapt)) == 0) {
                if constexpr (kMode == Mode::Mip) acc = colourMip(P, f.cw, kRgba, best, yMax);
                return active = false;
            }
            if (leapt) tPrev = -1;
            VF x, y, z, v[4];
            pk.at(t, x, y, z);
            cv.sample(x, y, z, kRgba ? 0xfu : 0x7u, v);
            pk.prefetchNext(cv, t);
            const VF lum =
                hn::MulAdd(hn::Set(df, kLumB), v[2],
                           hn::MulAdd(hn::Set(df, kLumG), v[1], hn::Mul(hn::Set(df, kLumR), v[0])));
            int used = count;
            if constexpr (kMode == Mode::Mip)
                mip(v, lum, count);
            else
                used = iso(t, lum, count);
            taken += uint64_t(used);
            pk.advance(used);
        }
        return true;
    }
};

/// castChannels (CpuRayCasterColour.cpp) for Multichannel, N samples at a time, resumable as
/// ColourRay: every visible channel marched in one walk down the ray, each with its own TF,
/// stopping on its own.
template <class T, Mode kMode>
struct ChannelsRay {
    const ColourFrame& f;
    const ChannelVolume<T>& cv;
    const Voxels<T>& vol;
    int n;
    Packets pk;
    glm::vec3 d;
    bool active;
    uint64_t taken = 0;
    glm::vec4 acc[kMaxDrawnChannels];
    float vMax[kMaxDrawnChannels], vPrev[kMaxDrawnChannels];
    float tPrev = -1;
    uint32_t want = 0;  ///< the channels still marched
    uint32_t live;      ///< the passes still marching

    ChannelsRay(const ColourFrame& frame, const ChannelVolume<T>& v, const Voxels<T>& vx,
                const Ray& ray)
        : f(frame),
          cv(v),
          vol(vx),
          n(int(frame.passes.size())),
          pk(frame.passes.front().c, ray, {vx.nx, vx.ny, vx.nz}),
          d(ray.d),
          active(ray.hits()),
          live((1u << n) - 1) {
        for (int i = 0; i < n; ++i) {
            acc[i] = glm::vec4(0.0f), vMax[i] = 0, vPrev[i] = 0;
            want |= 1u << f.passes[size_t(i)].channel;
        }
    }

    HWY_INLINE int iso(int i, VF t, VF v, int count, bool& done) {
        const DF df;
        const Pass& P = f.passes[size_t(i)];
        const intptr_t l = hn::FindFirstTrue(
            df, hn::And(hn::FirstN(df, size_t(count)), hn::Ge(v, hn::Set(df, P.c.isoRaw))));
        done = l >= 0;
        if (!done) {
            vPrev[i] = hn::ExtractLane(v, size_t(count - 1));
            return count;
        }
        const size_t at = size_t(l);
        float tp = tPrev, vp = vPrev[i];
        if (at > 0) {
            tp = hn::ExtractLane(t, at - 1);
            vp = hn::ExtractLane(v, at - 1);
        } else if (pk.planeBefore(tp)) {
            vp = vol.template one<true>(pk.texO + tp * pk.texD, P.channel);
        }
        const float th =
            isoCrossing(tp, vp, hn::ExtractLane(t, at), hn::ExtractLane(v, at), P.c.isoRaw);
        acc[i] = channelIsoHit<T, true>(P, vol, pk.texO + th * pk.texD, d);
        return int(l) + 1;
    }

    glm::vec4 colour() const { return acc[0]; }  ///< once done

    /// Marches on by about `budget` sample positions; false once the ray is done (acc[0]: the
    /// channels combined).
    bool step(int budget) {
        const DF df;
        VF t;
        bool leapt;
        for (int count, spent = 0; spent < budget; spent += count) {
            if (!live || (count = pk.next(t, leapt)) == 0) {
                if constexpr (kMode == Mode::Mip)
                    for (int i = 0; i < n; ++i) acc[i] = channelMip(f.passes[size_t(i)], vMax[i]);
                acc[0] = combineChannels(acc, n, f.additive);
                return active = false;
            }
            if (leapt) tPrev = -1;
            VF x, y, z, v[kMaxDrawnChannels];
            pk.at(t, x, y, z);
            cv.sample(x, y, z, want, v);
            pk.prefetchNext(cv, t);
            for (int i = 0; i < n; ++i) {
                if (!(live & (1u << i))) continue;
                const int ch = f.passes[size_t(i)].channel;
                bool done = false;
                int used = count;
                if constexpr (kMode == Mode::Mip)
                    vMax[i] = std::max(
                        vMax[i],
                        hn::GetLane(hn::MaxOfLanes(
                            df, hn::IfThenElseZero(hn::FirstN(df, size_t(count)), v[ch]))));
                else
                    used = iso(i, t, v[ch], count, done);
                taken += uint64_t(used);
                if (done) live &= ~(1u << i), want &= ~(1u << ch);
            }
            tPrev = hn::ExtractLane(t, size_t(count - 1));
            pk.advance(count);
        }
        return true;
    }
};

/// Sample positions a ray of a block marches before the next takes its turn: the rays of a block
/// go through the same depth range one after the other, so the voxels one ray brought into the
/// cache serve its neighbours.
constexpr int kColourSegment = 32;

/// The rays of block (b.bx, b.by), made by make(ray), marched in turns and laid over target.
template <class R, class Make>
uint64_t marchRays(const RayContext& geo, const SimdBlock& b, FloatImage& target, Make&& make) {
    const int x1 = std::min(b.bx + kBlock, target.width),
              y1 = std::min(b.by + kBlock, target.height);
    std::vector<R> rays;
    rays.reserve(size_t(kBlock * kBlock));
    int active[kBlock * kBlock], live = 0;
    for (int py = b.by; py < y1; ++py)
        for (int px = b.bx; px < x1; ++px) {
            Ray ray = makeRay(geo, float(px) + 0.5f, float(py) + 0.5f);
            if (geo.s.jitter)
                ray.jitter = rayJitter(px + geo.s.jitterOrigin.x, py + geo.s.jitterOrigin.y);
            rays.push_back(make(ray));
            if (rays.back().active) active[live++] = int(rays.size()) - 1;
        }
    while (live > 0) {
        int still = 0;
        for (int a = 0; a < live; ++a)
            if (rays[size_t(active[a])].step(kColourSegment)) active[still++] = active[a];
        live = still;
    }
    uint64_t samples = 0;
    size_t i = 0;
    for (int py = b.by; py < y1; ++py)
        for (int px = b.bx; px < x1; ++px, ++i) {
            samples += rays[i].taken;
            blendOver(target, px, py, rays[i].colour());
        }
    return samples;
}

/// Rgb / Rgba composite for the rays of a block, N at a time, one lane per ray (as the grey
/// loop's marchBlock): each turn every live lane takes its ray's next scalar step (castColour's
/// sample, or a leap over empty cells read from the map where the lane has left its last cube),
/// so a gather reads N neighbouring rays' voxels, a few cache lines, where N samples of one ray
/// read as many slices. A lane whose ray ends takes the block's next ray.
template <class T, Interpretation kInterp>
struct LaneMarch {
    static constexpr bool kRgba = kInterp == Interpretation::Rgba;
    static constexpr bool kChannels = kInterp == Interpretation::Multichannel;
    const ColourFrame& f;
    const Pass& P;
    const RayContext& c;
    const ChannelVolume<T>& cv;
    using F = BlockRays;
    const BlockRays& br;
    /// Per ray of the block: its colour and samples once done.
    glm::vec4 rayAcc[BlockRays::kRays];
    uint64_t rayTaken[BlockRays::kRays];
    std::vector<int> queue;
    size_t next = 0;
    static constexpr size_t kMax = hn::MaxLanes(DF());
    /// Multichannel: a colour a pass; else one
    static constexpr int kAcc = kChannels ? kMaxDrawnChannels : 1;
    HWY_ALIGN float lt0[kMax], ldt[kMax], liDt[kMax], lLen[kMax], lLeave[kMax], lo[3][kMax],
        ld[3][kMax], le[3][kMax], lnO[3][kMax], lacc[kAcc][4][kMax];
    /// lPasses: Multichannel, the passes still marching (bit i: pass i)
    /// lAOff: Rgba in perspective, the offset of the lane's ray's A table in f.aStepPairs (-1:
    /// none, pow() per sample)
    HWY_ALIGN int32_t lk[kMax], lkEnd[kMax], lTaken[kMax], lSeen[kMax], lPasses[kMax], lAOff[kMax];
    int nPasses;
    uint32_t want = 0;  ///< the channels the passes draw
    int slot[kMax];
    int turns = 0;
    static constexpr int kPrefetchSteps = 8;  ///< how far ahead turn() prefetches, in steps
    /// What the lanes read for their last samples (the reads are the data's wherever a lane's
    /// ray is: a lane that takes a new ray keeps them)
    typename ChannelVolume<T>::template Held<2> heldPairs;
    typename ChannelVolume<T>::template Held<4> heldWide;

    CellLeap cl;

    LaneMarch(const ColourFrame& frame, const ChannelVolume<T>& v, const BlockRays& rays)
        : f(frame), P(frame.passes[0]), c(P.c), cv(v), br(rays), cl(c) {
        nPasses = kChannels ? int(f.passes.size()) : 1;
        for (const Pass& q : f.passes) want |= 1u << q.channel;
        for (int i = 0; i < br.count; ++i) {
            rayAcc[i] = glm::vec4(0.0f);
            rayTaken[i] = 0;
            if (br.k[i] <= br.kEnd[i]) queue.push_back(i);
        }
    }

    /// Lane l's ray is done (its state back to its plan) and it takes the next queued ray.
    void refill(int l) {
        if (slot[l] >= 0) {
            glm::vec4 q[kAcc];
            for (int i = 0; i < nPasses; ++i)
                q[i] = {lacc[i][0][l], lacc[i][1][l], lacc[i][2][l], lacc[i][3][l]};
            rayAcc[slot[l]] = kChannels ? combineChannels(q, nPasses, f.additive) : q[0];
            rayTaken[slot[l]] = uint64_t(lTaken[l]);
        }
        slot[l] = -1;
        lk[l] = 0, lkEnd[l] = -1, lTaken[l] = 0, lLeave[l] = -1e30f, lSeen[l] = 0, lAOff[l] = -1;
        lPasses[l] = int32_t((1u << nPasses) - 1);
        for (int i = 0; i < nPasses; ++i)
            lacc[i][0][l] = lacc[i][1][l] = lacc[i][2][l] = lacc[i][3][l] = 0;
        if (next >= queue.size()) return;
        const int r = slot[l] = queue[next++];
        lt0[l] = br.f[F::kT0][r], ldt[l] = br.f[F::kDt][r], liDt[l] = br.f[F::kIDt][r];
        lLen[l] = br.f[F::kLen][r] / c.opacityUnit;
        if (const float* table = kRgba ? f.aSteps.find(br.f[F::kLen][r]) : nullptr)
            lAOff[l] = int32_t(table - f.aSteps.alphas);
        lk[l] = br.k[r], lkEnd[l] = br.kEnd[r];
        for (int a = 0; a < 3; ++a) {
            lo[a][l] = br.f[F::kOX + a][r], ld[a][l] = br.f[F::kDX + a][r];
            le[a][l] = br.f[F::kEX + a][r], lnO[a][l] = br.f[F::kNX + a][r];
        }
    }

    /// The map for the lanes of `need` at their t: a lane in an empty cube leaps (k to the
    /// first plane after it); returns the lanes that leapt.
    HWY_INLINE Mask leap(Mask need, VF t, VI& k) {
        const DF df;
        const DI di;
        VF x = hn::MulAdd(t, hn::Load(df, ld[0]), hn::Load(df, lo[0]));
        VF y = hn::MulAdd(t, hn::Load(df, ld[1]), hn::Load(df, lo[1]));
        VF z = hn::MulAdd(t, hn::Load(df, ld[2]), hn::Load(df, lo[2]));
        x = hn::Min(hn::Max(x, hn::Zero(df)), cv.maxX);  // GL's clamp to edge, as emptyAt
        y = hn::Min(hn::Max(y, hn::Zero(df)), cv.maxY);
        z = hn::Min(hn::Max(z, hn::Zero(df)), cv.maxZ);
        const VF d[3] = {hn::Load(df, ld[0]), hn::Load(df, ld[1]), hn::Load(df, ld[2])};
        const VF e[3] = {hn::Load(df, le[0]), hn::Load(df, le[1]), hn::Load(df, le[2])};
        const VF nO[3] = {hn::Load(df, lnO[0]), hn::Load(df, lnO[1]), hn::Load(df, lnO[2])};
        VF tc;
        const Mask empty = hn::And(need, cl.at(x, y, z, d, e, nO, tc));
        hn::Store(hn::IfThenElse(need, tc, hn::Load(df, lLeave)), df, lLeave);
        if (hn::AllFalse(df, empty)) return empty;
        const VF kc =
            CellLeap::planeAfter(tc, hn::Load(df, lt0), hn::Load(df, liDt), hn::Load(di, lkEnd));
        const VI kNew = hn::Max(hn::Add(k, hn::Set(di, 1)), hn::ConvertTo(di, kc));
        k = hn::IfThenElse(hn::RebindMask(di, empty), kNew, k);
        hn::Store(k, di, lk);
        return empty;
    }

    /// One turn: every live lane's next sample composited (or its leap); returns the live lanes.
    HWY_INLINE Mask turn(Mask live) {
        const DF df;
        const DI di;
        VI k = hn::Load(di, lk);
        VF t = hn::MulAdd(hn::ConvertTo(df, k), hn::Load(df, ldt), hn::Load(df, lt0));
        Mask take = live;
        if (c.dist) {
            // A lane whose last sample was visible reads the map once it sees through.
            const Mask seen = hn::RebindMask(df, hn::Ne(hn::Load(di, lSeen), hn::Zero(di)));
            const Mask need = hn::AndNot(seen, hn::And(live, hn::Ge(t, hn::Load(df, lLeave))));
            if (!hn::AllFalse(df, need)) {
                take = hn::AndNot(leap(need, t, k), live);
                t = hn::MulAdd(hn::ConvertTo(df, k), hn::Load(df, ldt), hn::Load(df, lt0));
            }
        }
        const VF x = hn::MulAdd(t, hn::Load(df, ld[0]), hn::Load(df, lo[0]));
        const VF y = hn::MulAdd(t, hn::Load(df, ld[1]), hn::Load(df, lo[1]));
        const VF z = hn::MulAdd(t, hn::Load(df, ld[2]), hn::Load(df, lo[2]));
        VF v[kChannels ? kMaxDrawnChannels : 4];
#if HWY_TARGET != HWY_SCALAR
        if constexpr (sizeof(T) == 1 && !kChannels)
            cv.samplePairs(x, y, z, take, heldPairs, v);
        else
#endif
            cv.sampleHeld(x, y, z, kChannels ? want : kRgba ? 0xfu : 0x7u, take, heldWide, v);
        if (turns++ % 2 == 0) {
            const VF ta = hn::MulAdd(hn::Set(df, float(kPrefetchSteps)), hn::Load(df, ldt), t);
            cv.prefetch(hn::MulAdd(ta, hn::Load(df, ld[0]), hn::Load(df, lo[0])),
                        hn::MulAdd(ta, hn::Load(df, ld[1]), hn::Load(df, lo[1])),
                        hn::MulAdd(ta, hn::Load(df, ld[2]), hn::Load(df, lo[2])));
        }
        Mask visible;
        VI taken;  // the samples the lanes took (Multichannel: one a pass still marching)
        if constexpr (kChannels) {
            live = hn::And(live, compositeChannels(v, take, visible, taken));
        } else {
            live = hn::And(live, compositeColour(v, take, visible));
            taken = hn::IfThenElseZero(hn::RebindMask(di, take), hn::Set(di, 1));
        }
        const VI seenNow = hn::VecFromMask(di, hn::RebindMask(di, visible));
        hn::Store(hn::IfThenElse(hn::RebindMask(di, take), seenNow, hn::Load(di, lSeen)), di,
                  lSeen);
        hn::Store(hn::Add(hn::Load(di, lTaken), taken), di, lTaken);
        k = hn::Add(k, hn::IfThenElseZero(hn::RebindMask(di, take), hn::Set(di, 1)));
        hn::Store(k, di, lk);
        return hn::AndNot(hn::RebindMask(df, hn::Gt(k, hn::Load(di, lkEnd))), live);
    }

    /// Rgb / Rgba: the lanes of take add sample v over their colour; visible: where its opacity
    /// is above 0. Returns the lanes not yet opaque.
    HWY_INLINE Mask compositeColour(const VF* v, Mask take, Mask& visible) {
        const DF df;
        const DI di;
        const VF one = hn::Set(df, 1.0f), zero = hn::Zero(df);
        auto window = [&](VF raw) {
            return hn::Min(
                hn::Max(hn::MulAdd(raw, hn::Set(df, f.cw.scale), hn::Set(df, f.cw.offset)), zero),
                one);
        };
        VF al;
        if constexpr (kRgba) {
            const VF a = window(v[3]);
            // One step for every ray (orthographic): its table; else the table of each ray's
            // step. pow() where A is steep or a ray has no table.
            const uint32_t* table = f.alphaOfA.empty() ? f.aStepPairs : f.alphaOfA.data();
            if (!table) {
                al = correctAlphas(a, hn::Load(df, lLen));
            } else {
                VI i;
                VF wt;
                lutPosition(a, i, wt);
                Mask slow = hn::Gt(a, hn::Set(df, ColourFrame::kSteepA));
                if (f.alphaOfA.empty()) {
                    const VI off = hn::Load(di, lAOff);
                    i = hn::Add(i, hn::Max(off, hn::Zero(di)));
                    slow = hn::Or(slow, hn::RebindMask(df, hn::Lt(off, hn::Zero(di))));
                }
                al = lutAlpha(table, i, wt);
                if (!hn::AllFalse(df, slow))
                    al = hn::IfThenElse(slow, correctAlphas(a, hn::Load(df, lLen)), al);
            }
        } else {
            const VF lum =
                hn::MulAdd(hn::Set(df, kLumB), v[2],
                           hn::MulAdd(hn::Set(df, kLumG), v[1], hn::Mul(hn::Set(df, kLumR), v[0])));
            VI i;
            VF wt;
            lutPosition(hn::MulAdd(lum, hn::Set(df, c.vScale), hn::Set(df, c.vOffset)), i, wt);
            al = lutAlpha(P.alphaPairs.data(), i, wt);
            if (!(c.s.lutStep > 0)) al = correctAlphas(al, hn::Load(df, lLen));
        }
        al = hn::IfThenElseZero(take, al);
        visible = hn::Gt(al, zero);
        const VF accA = hn::Load(df, lacc[0][3]);
        const VF w = hn::Mul(hn::Sub(one, accA), al);
        for (int ch = 0; ch < 3; ++ch)
            hn::Store(hn::MulAdd(w, window(v[ch]), hn::Load(df, lacc[0][ch])), df, lacc[0][ch]);
        const VF a = hn::Add(accA, w);
        hn::Store(a, df, lacc[0][3]);
        return hn::Not(hn::Ge(a, hn::Set(df, c.opaque)));
    }

    /// Multichannel: every pass still marching in a lane of take adds its channel's sample
    /// through its TF over its own colour, and stops once opaque (castChannels). visible: where
    /// some pass's opacity is above 0; taken: the passes that sampled. Returns the lanes with a
    /// pass left.
    HWY_INLINE Mask compositeChannels(const VF* v, Mask take, Mask& visible, VI& taken) {
        const DF df;
        const DI di;
        const VF one = hn::Set(df, 1.0f), zero = hn::Zero(df);
        VI passes = hn::Load(di, lPasses);
        visible = hn::FirstN(df, 0);
        taken = hn::Zero(di);
        for (int i = 0; i < nPasses; ++i) {
            const VI bit = hn::Set(di, int32_t(1u << i));
            const Mask on = hn::And(take, hn::RebindMask(df, hn::TestBit(passes, bit)));
            if (hn::AllFalse(df, on)) continue;
            taken = hn::Sub(taken, hn::VecFromMask(di, hn::RebindMask(di, on)));
            const Pass& Q = f.passes[size_t(i)];
            VI li;
            VF wt;
            lutPosition(hn::MulAdd(v[Q.channel], hn::Set(df, Q.c.vScale), hn::Set(df, Q.c.vOffset)),
                        li, wt);
            // Alpha and colour in one read (packAlphaShade, packAlphaRgb) where the frame allows.
            VF rgb[3] = {zero, zero, zero};
            const bool hued = !Q.alphaShade.empty();
            const bool both = hued || !Q.alphaRgb.empty();
            VF shade = zero;
            VF al = hued   ? lutAlphaShade(Q.alphaShade.data(), li, wt, shade)
                    : both ? lutAlphaRgb(Q.alphaRgb.data(), li, wt, Q.colours, rgb)
                           : lutAlpha(Q.alphaPairs.data(), li, wt);
            if (!(Q.c.s.lutStep > 0)) al = correctAlphas(al, hn::Load(df, lLen));
            al = hn::IfThenElseZero(on, al);
            const Mask vis = hn::Gt(al, zero);
            if (hn::AllFalse(df, vis)) continue;
            visible = hn::Or(visible, vis);
            if (!both) lutColours(Q.rgb.data(), li, wt, rgb[0], rgb[1], rgb[2]);
            if (hued)
                for (int ch = 0; ch < 3; ++ch)
                    if (Q.colours & (1u << ch)) rgb[ch] = hn::Mul(shade, hn::Set(df, Q.hue[ch]));
            float(&acc)[4][kMax] = lacc[i];
            const VF accA = hn::Load(df, acc[3]);
            const VF w = hn::Mul(hn::Sub(one, accA), al);
            for (int ch = 0; ch < 3; ++ch)  // (a component no LUT entry has stays 0)
                if (Q.colours & (1u << ch))
                    hn::Store(hn::MulAdd(w, rgb[ch], hn::Load(df, acc[ch])), df, acc[ch]);
            const VF a = hn::Add(accA, w);
            hn::Store(a, df, acc[3]);
            passes = hn::AndNot(
                hn::IfThenElseZero(hn::RebindMask(di, hn::Ge(a, hn::Set(df, Q.c.opaque))), bit),
                passes);
        }
        if (f.canFill) {
            // The additive blend clamps the passes' sum to 1 (combineChannels) and later samples
            // only add to it: a lane whose sum has reached 1 in red, green, blue and alpha is
            // drawn whatever its passes add, and ends (the same picture, fewer samples).
            Mask full = take;
            for (int ch = 0; ch < 4; ++ch) {
                VF sum = hn::Load(df, lacc[0][ch]);
                for (int i = 1; i < nPasses; ++i) sum = hn::Add(sum, hn::Load(df, lacc[i][ch]));
                full = hn::And(full, hn::Ge(sum, one));
            }
            passes = hn::IfThenZeroElse(hn::RebindMask(di, full), passes);
        }
        hn::Store(passes, di, lPasses);
        return hn::RebindMask(df, hn::Ne(passes, hn::Zero(di)));
    }

    /// Marches every queued ray; their colours and samples end in `rays`.
    void run() {
        const DF df;
        const int n = int(hn::Lanes(df));
        for (int l = 0; l < n; ++l) slot[l] = -1, refill(l);
        HWY_ALIGN int32_t liveI[kMax];
        auto liveOf = [&] {
            for (int l = 0; l < n; ++l) liveI[l] = slot[l] >= 0 ? -1 : 0;
            return hn::RebindMask(df, hn::Ne(hn::Load(DI(), liveI), hn::Zero(DI())));
        };
        Mask live = liveOf();
        while (!hn::AllFalse(df, live)) {
            live = turn(live);
            const int alive = int(hn::CountTrue(df, live));
            if (alive == 0 || (next < queue.size() && n - alive >= std::max(1, n / 4))) {
                hn::Store(hn::VecFromMask(DI(), hn::RebindMask(DI(), live)), DI(), liveI);
                for (int l = 0; l < n; ++l)
                    if (!liveI[l]) refill(l);
                live = liveOf();
            }
        }
    }
};

template <class T, Interpretation kInterp>
uint64_t marchLanes(const ColourFrame& f, const ChannelVolume<T>& cv, const SimdBlock& b,
                    FloatImage& target) {
    const int bw = std::min(kBlock, target.width - b.bx),
              bh = std::min(kBlock, target.height - b.by);
    BlockRays rays;
    rays.plan(f.passes.front().c, b.bx, b.by, bw, bh);
    LaneMarch<T, kInterp> lm(f, cv, rays);
    lm.run();
    uint64_t samples = 0;
    for (int i = 0; i < rays.count; ++i) {
        samples += lm.rayTaken[i];
        blendOver(target, b.bx + i % bw, b.by + i / bw, lm.rayAcc[i]);
    }
    return samples;
}

template <class T, Mode kMode>
uint64_t drawColourBlockT(const ColourFrame& f, const SimdBlock& b, FloatImage& target) {
    const ChannelVolume<T> cv(b.data, b.bytes, b.nx, b.ny, b.nz, f.channels);
    if constexpr (kMode == Mode::Composite) {
        switch (f.interp) {
            case Interpretation::Rgb:
                return marchLanes<T, Interpretation::Rgb>(f, cv, b, target);
            case Interpretation::Rgba:
                return marchLanes<T, Interpretation::Rgba>(f, cv, b, target);
            default:
                return marchLanes<T, Interpretation::Multichannel>(f, cv, b, target);
        }
    } else {
        const size_t sx = size_t(f.channels);
        const Voxels<T> vol{
            static_cast<const T*>(b.data),   b.nx, b.ny, b.nz, sx, sx * size_t(b.nx),
            sx * size_t(b.nx) * size_t(b.ny)};
        const RayContext& geo = f.passes.front().c;
        switch (f.interp) {
            case Interpretation::Rgb:
                return marchRays<ColourRay<T, kMode, false>>(geo, b, target, [&](const Ray& r) {
                    return ColourRay<T, kMode, false>(f, cv, vol, r);
                });
            case Interpretation::Rgba:
                return marchRays<ColourRay<T, kMode, true>>(geo, b, target, [&](const Ray& r) {
                    return ColourRay<T, kMode, true>(f, cv, vol, r);
                });
            default:
                return marchRays<ChannelsRay<T, kMode>>(geo, b, target, [&](const Ray& r) {
                    return ChannelsRay<T, kMode>(f, cv, vol, r);
                });
        }
    }
}

uint64_t DrawColourBlockSimd(const ColourFrame& f, const SimdBlock& b, FloatImage& target) {
    auto run = [&]<class T>(const T*) {
        switch (f.passes.front().c.s.mode) {
            case Mode::Composite:
                return drawColourBlockT<T, Mode::Composite>(f, b, target);
            case Mode::Mip:
                return drawColourBlockT<T, Mode::Mip>(f, b, target);
            case Mode::Iso:
                break;
        }
        return drawColourBlockT<T, Mode::Iso>(f, b, target);
    };
    return b.type == SampleType::UInt8 ? run(static_cast<const uint8_t*>(nullptr))
                                       : run(static_cast<const uint16_t*>(nullptr));
}

}  // namespace voxwall::render::cpu::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace voxwall::render::cpu {

HWY_EXPORT(DrawColourBlockSimd);

uint64_t drawColourBlockSimd(const ColourFrame& f, const SimdBlock& b, FloatImage& target) {
    return HWY_DYNAMIC_DISPATCH(DrawColourBlockSimd)(f, b, target);
}

}  // namespace voxwall::render::cpu
#endif
