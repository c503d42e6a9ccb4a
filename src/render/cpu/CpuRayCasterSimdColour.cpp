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

    /// The trilinear value of the channel at bit `shift` of the corners' words g.
    HWY_INLINE VF trilinear(const Corners& k, const VU* g, int shift) const {
        const DF df;
        const DI di;
        VF e[8];
        for (int i = 0; i < 8; ++i)
            e[i] =
                hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRightSame(g[i], shift), mask)));
        const VF c00 = hn::MulAdd(k.fx, hn::Sub(e[1], e[0]), e[0]);
        const VF c10 = hn::MulAdd(k.fx, hn::Sub(e[3], e[2]), e[2]);
        const VF c01 = hn::MulAdd(k.fx, hn::Sub(e[5], e[4]), e[4]);
        const VF c11 = hn::MulAdd(k.fx, hn::Sub(e[7], e[6]), e[6]);
        const VF c0 = hn::MulAdd(k.fy, hn::Sub(c10, c00), c00);
        const VF c1 = hn::MulAdd(k.fy, hn::Sub(c11, c01), c01);
        return hn::MulAdd(k.fz, hn::Sub(c1, c0), c0);
    }

    /// The channels in `want` (bit c: channel c) at texel coordinates (x, y, z), into v[c].
    HWY_INLINE void sample(VF x, VF y, VF z, uint32_t want, VF* v) const {
        const Corners k = corners(x, y, z);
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
    VF vc0, vdc, vj, vso, vsd;

    Packets(const RayContext& ctx, const Ray& ray, glm::ivec3 dims)
        : c(ctx),
          m(ctx, ray),
          texO(ray.o * ctx.texA + ctx.texB),
          texD(ray.d * ctx.texA),
          n(dims),
          kFirst(m.k) {
        const DF df;
        vc0 = hn::Set(df, c.c0);
        vdc = hn::Set(df, c.dc);
        vj = hn::Set(df, m.j);
        vso = hn::Set(df, m.so);
        vsd = hn::Set(df, m.sd);
    }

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
            t = hn::Div(hn::Sub(hn::Add(vc0, hn::Mul(hn::Add(kf, vj), vdc)), vso), vsd);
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
    HWY_INLINE void at(VF t, VF& x, VF& y, VF& z) const {
        const DF df;
        x = hn::MulAdd(t, hn::Set(df, texD.x), hn::Set(df, texO.x));
        y = hn::MulAdd(t, hn::Set(df, texD.y), hn::Set(df, texO.y));
        z = hn::MulAdd(t, hn::Set(df, texD.z), hn::Set(df, texO.z));
    }
};

/// correctAlpha (the opacity over lenUnits units) for N samples; 0 where a is 0.
HWY_INLINE VF correctAlphas(VF a, float lenUnits) {
    const DF df;
    const VF one = hn::Set(df, 1.0f), zero = hn::Zero(df);
    const VF t = hn::Sub(one, a);
    const VF p =
        hn::Exp(df, hn::Mul(hn::Set(df, lenUnits), hn::Log(df, hn::Max(t, hn::Set(df, 1e-30f)))));
    const VF al = hn::IfThenElse(hn::Le(t, zero), one, hn::Sub(one, p));
    return hn::IfThenElseZero(hn::Gt(a, zero), al);
}

/// The samples of lanes 0..count - 1 (opacities al, colours rgb) over acc, front to back; ends at
/// early termination. Returns the samples used (count, or up to the one that made acc opaque)
/// and sets done there.
HWY_INLINE int over(const LaneShifts& ls, const RayContext& c, VF al, const VF* rgb, int count,
                    glm::vec4& acc, bool& done) {
    const DF df;
    const OverWeights ow = overWeights(ls, 1.0f - acc.a, al);
    const intptr_t l = hn::FindFirstTrue(
        df, hn::And(hn::FirstN(df, size_t(count)),
                    hn::Ge(hn::Sub(hn::Set(df, 1.0f), ow.after), hn::Set(df, c.opaque))));
    const int used = l >= 0 ? int(l) + 1 : count;
    const VF wgt = hn::IfThenElseZero(hn::FirstN(df, size_t(used)), ow.weight);
    acc.r += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, rgb[0])));
    acc.g += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, rgb[1])));
    acc.b += hn::GetLane(hn::SumOfLanes(df, hn::Mul(wgt, rgb[2])));
    acc.a = 1.0f - hn::ExtractLane(ow.after, size_t(used - 1));
    done = l >= 0;
    return used;
}

/// castColour (CpuRayCasterColour.cpp) for Rgb / Rgba, N samples at a time.
template <class T, Mode kMode, bool kRgba>
struct ColourRay {
    const ColourFrame& f;
    const Pass& P;
    const RayContext& c;
    const ChannelVolume<T>& cv;
    const Voxels<T>& vol;
    float lenUnits = 0;
    bool corrected = false;
    glm::vec4 acc{0.0f};
    float best[4] = {0, 0, 0, 0};
    float yMax = 0, tPrev = -1, yPrev = 0;

    ColourRay(const ColourFrame& frame, const ChannelVolume<T>& v, const Voxels<T>& vx)
        : f(frame), P(frame.passes[0]), c(P.c), cv(v), vol(vx) {}

    HWY_INLINE VF window(VF raw) const {
        const DF df;
        const VF u = hn::MulAdd(raw, hn::Set(df, f.cw.scale), hn::Set(df, f.cw.offset));
        return hn::Min(hn::Max(u, hn::Zero(df)), hn::Set(df, 1.0f));
    }

    /// Composite: returns the samples used; done at early termination.
    HWY_INLINE int composite(const VF* v, VF y, int count, bool& done) {
        const DF df;
        VF al;
        if constexpr (kRgba) {
            al = correctAlphas(window(v[3]), lenUnits);
        } else {
            VI i;
            VF wt;
            lutPosition(hn::MulAdd(y, hn::Set(df, c.vScale), hn::Set(df, c.vOffset)), i, wt);
            al = lutAlpha(P.alphaPairs.data(), i, wt);
            if (!corrected) al = correctAlphas(al, lenUnits);
        }
        al = hn::IfThenElseZero(hn::FirstN(df, size_t(count)), al);
        done = false;
        if (hn::AllFalse(df, hn::Gt(al, hn::Zero(df)))) return count;
        const VF rgb[3] = {window(v[0]), window(v[1]), window(v[2])};
        return over(cv, c, al, rgb, count, acc, done);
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
    HWY_INLINE int iso(VF t, VF y, int count, const Packets& pk, glm::vec3 d, bool& done) {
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

    glm::vec4 cast(const Ray& ray, uint64_t& samples) {
        if (!ray.hits()) return glm::vec4(0.0f);
        const DF df;
        Packets pk(c, ray, {vol.nx, vol.ny, vol.nz});
        lenUnits = ray.step(c) / c.opacityUnit;
        corrected = c.s.lutStep > 0;
        VF t;
        bool leapt, done = false;
        for (int count; !done && (count = pk.next(t, leapt)) > 0;) {
            if (leapt) tPrev = -1;
            VF x, y, z, v[4];
            pk.at(t, x, y, z);
            cv.sample(x, y, z, kRgba ? 0xfu : 0x7u, v);
            const VF lum =
                hn::MulAdd(hn::Set(df, kLumB), v[2],
                           hn::MulAdd(hn::Set(df, kLumG), v[1], hn::Mul(hn::Set(df, kLumR), v[0])));
            int used = count;
            if constexpr (kMode == Mode::Composite)
                used = composite(v, lum, count, done);
            else if constexpr (kMode == Mode::Mip)
                mip(v, lum, count);
            else
                used = iso(t, lum, count, pk, ray.d, done);
            samples += uint64_t(used);
            pk.advance(used);
        }
        if constexpr (kMode == Mode::Mip) acc = colourMip(P, f.cw, kRgba, best, yMax);
        return acc;
    }
};

/// castChannels (CpuRayCasterColour.cpp) for Multichannel, N samples at a time: every visible
/// channel marched in one walk down the ray, each with its own TF, stopping on its own.
template <class T, Mode kMode>
struct ChannelsRay {
    const ColourFrame& f;
    const ChannelVolume<T>& cv;
    const Voxels<T>& vol;
    int n;
    glm::vec4 acc[kMaxDrawnChannels];
    float vMax[kMaxDrawnChannels], vPrev[kMaxDrawnChannels];
    float tPrev = -1, lenUnits = 0;
    uint32_t want = 0;  ///< the channels still marched

    ChannelsRay(const ColourFrame& frame, const ChannelVolume<T>& v, const Voxels<T>& vx)
        : f(frame), cv(v), vol(vx), n(int(frame.passes.size())) {}

    /// Pass i's samples v: returns those it used; done when it ends here.
    HWY_INLINE int composite(int i, VF v, int count, bool& done) {
        const DF df;
        const Pass& P = f.passes[size_t(i)];
        VI li;
        VF wt;
        lutPosition(hn::MulAdd(v, hn::Set(df, P.c.vScale), hn::Set(df, P.c.vOffset)), li, wt);
        VF al = lutAlpha(P.alphaPairs.data(), li, wt);
        if (!(P.c.s.lutStep > 0)) al = correctAlphas(al, lenUnits);
        al = hn::IfThenElseZero(hn::FirstN(df, size_t(count)), al);
        done = false;
        if (hn::AllFalse(df, hn::Gt(al, hn::Zero(df)))) return count;
        VF rgb[3];
        lutColours(P.rgb.data(), li, wt, rgb[0], rgb[1], rgb[2]);
        return over(cv, P.c, al, rgb, count, acc[i], done);
    }

    HWY_INLINE int iso(int i, VF t, VF v, int count, const Packets& pk, glm::vec3 d, bool& done) {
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

    glm::vec4 cast(const Ray& ray, uint64_t& samples) {
        if (!ray.hits()) return glm::vec4(0.0f);
        const DF df;
        const RayContext& c = f.passes.front().c;
        Packets pk(c, ray, {vol.nx, vol.ny, vol.nz});
        lenUnits = ray.step(c) / c.opacityUnit;
        for (int i = 0; i < n; ++i) {
            acc[i] = glm::vec4(0.0f), vMax[i] = 0, vPrev[i] = 0;
            want |= 1u << f.passes[size_t(i)].channel;
        }
        uint32_t live = (1u << n) - 1;  // the passes still marching
        VF t;
        bool leapt;
        for (int count; live && (count = pk.next(t, leapt)) > 0;) {
            if (leapt) tPrev = -1;
            VF x, y, z, v[kMaxDrawnChannels];
            pk.at(t, x, y, z);
            cv.sample(x, y, z, want, v);
            for (int i = 0; i < n; ++i) {
                if (!(live & (1u << i))) continue;
                const int ch = f.passes[size_t(i)].channel;
                bool done = false;
                int used = count;
                if constexpr (kMode == Mode::Composite)
                    used = composite(i, v[ch], count, done);
                else if constexpr (kMode == Mode::Mip)
                    vMax[i] = std::max(
                        vMax[i],
                        hn::GetLane(hn::MaxOfLanes(
                            df, hn::IfThenElseZero(hn::FirstN(df, size_t(count)), v[ch]))));
                else
                    used = iso(i, t, v[ch], count, pk, ray.d, done);
                samples += uint64_t(used);
                if (done) live &= ~(1u << i), want &= ~(1u << ch);
            }
            tPrev = hn::ExtractLane(t, size_t(count - 1));
            pk.advance(count);
        }
        if constexpr (kMode == Mode::Mip)
            for (int i = 0; i < n; ++i) acc[i] = channelMip(f.passes[size_t(i)], vMax[i]);
        return combineChannels(acc, n, f.additive);
    }
};

template <class T, Mode kMode>
uint64_t drawColourBlockT(const ColourFrame& f, const SimdBlock& b, FloatImage& target) {
    const ChannelVolume<T> cv(b.data, b.bytes, b.nx, b.ny, b.nz, f.channels);
    const size_t sx = size_t(f.channels);
    const Voxels<T> vol{static_cast<const T*>(b.data),   b.nx, b.ny, b.nz, sx, sx * size_t(b.nx),
                        sx * size_t(b.nx) * size_t(b.ny)};
    const RayContext& geo = f.passes.front().c;
    auto each = [&](auto make) {
        return drawRays(geo, b.bx, b.by, target, [&](const Ray& ray, uint64_t& samples) {
            auto r = make();
            return r.cast(ray, samples);
        });
    };
    switch (f.interp) {
        case Interpretation::Rgb:
            return each([&] { return ColourRay<T, kMode, false>(f, cv, vol); });
        case Interpretation::Rgba:
            return each([&] { return ColourRay<T, kMode, true>(f, cv, vol); });
        default:
            return each([&] { return ChannelsRay<T, kMode>(f, cv, vol); });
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
