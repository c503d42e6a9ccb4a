// CpuRayCasterColour.h — what the colour ray caster's scalar loop (CpuRayCasterColour.cpp) and
// its Highway loop (CpuRayCasterSimdColour.cpp) share: the interleaved-channel reader, the
// frame's passes, the shading of iso hits, the MIP results and the channels' combination.
// Private to the render_cpu module.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "CpuRayCasterKernel.h"
#include "voxwall/render/Channels.h"

namespace voxwall::render::cpu {

/// The C interleaved channels of a level volume, read with GL's texture conventions (as Texels):
/// `n` channels from `first` at once, the trilinear weights computed once for all of them.
template <class T>
struct Voxels {
    const T* data;
    int nx, ny, nz;
    size_t sx, sy, sz;  ///< sample strides of x, y, z (sx = C)

    template <bool kLinear>
    void sample(glm::vec3 s, int first, int n, float* out) const {
        using Tx = Texels<T>;
        if constexpr (!kLinear) {
            const int x = int(Tx::clampTo(s.x + 0.5f, nx)), y = int(Tx::clampTo(s.y + 0.5f, ny));
            const int z = int(Tx::clampTo(s.z + 0.5f, nz));
            const T* p = data + size_t(x) * sx + size_t(y) * sy + size_t(z) * sz + size_t(first);
            for (int i = 0; i < n; ++i) out[i] = float(p[i]);
        } else {
            const float x = Tx::clampTo(s.x, nx), y = Tx::clampTo(s.y, ny),
                        z = Tx::clampTo(s.z, nz);
            const int x0 = int(x), y0 = int(y), z0 = int(z);
            const float fx = x - float(x0), fy = y - float(y0), fz = z - float(z0);
            const size_t dx = x0 + 1 < nx ? sx : 0, dy = y0 + 1 < ny ? sy : 0,
                         dz = z0 + 1 < nz ? sz : 0;
            const T* base =
                data + size_t(x0) * sx + size_t(y0) * sy + size_t(z0) * sz + size_t(first);
            for (int i = 0; i < n; ++i) {
                const T* p = base + i;
                const float c00 = float(p[0]) + fx * (float(p[dx]) - float(p[0]));
                const float c10 = float(p[dy]) + fx * (float(p[dy + dx]) - float(p[dy]));
                const float c01 = float(p[dz]) + fx * (float(p[dz + dx]) - float(p[dz]));
                const float c11 =
                    float(p[dz + dy]) + fx * (float(p[dz + dy + dx]) - float(p[dz + dy]));
                const float c0 = c00 + fy * (c10 - c00);
                const float c1 = c01 + fy * (c11 - c01);
                out[i] = c0 + fz * (c1 - c0);
            }
        }
    }
    template <bool kLinear>
    float one(glm::vec3 s, int c) const {
        float v;
        sample<kLinear>(s, c, 1, &v);
        return v;
    }
    template <bool kLinear>
    float luminance(glm::vec3 s) const {
        float v[3];
        sample<kLinear>(s, 0, 3, v);
        return kLumR * v[0] + kLumG * v[1] + kLumB * v[2];
    }
};

/// One march: the plan (window, iso and its colour from this pass's TF) and its tables.
struct Pass {
    RayContext c;
    std::vector<std::array<float, 4>> lut;  ///< alpha corrected for c.s.lutStep where > 0
    int channel = 0;                        ///< Multichannel: the channel marched
    std::vector<uint64_t> rgb;              ///< lut's colours for the SIMD loop (packRgb)
    std::vector<uint32_t> alphaPairs;       ///< lut's alphas for the SIMD loop (packAlphaPairs)
    /// Multichannel: alphaPairs and lut's colours by half entries (packAlphaRgb), the SIMD
    /// loop's one read a sample, where every pass's colours are close enough for it
    /// (kAlphaRgbBudget); empty elsewhere (alphaPairs and rgb).
    std::vector<uint64_t> alphaRgb;
    /// Multichannel: lut's alphas and shades of one hue (packAlphaShade), the SIMD loop's one
    /// read a sample from a 4 kB table, where the LUT's colours are one hue (within the budget
    /// below); empty elsewhere (alphaRgb, or alphaPairs and rgb).
    std::vector<uint32_t> alphaShade;
    std::array<float, 3> hue{0, 0, 0};
    /// The colour components (bit c: red, green, blue) some LUT entry has above 0: the SIMD
    /// loop composites only these (a pure red, green or blue channel adds one).
    uint32_t colours = 7;
};

/// How far the colours of a multichannel frame's passes may be from their LUTs' lerp, summed
/// over the passes (additive blend; the largest for max) for the SIMD loop to read packAlphaRgb's
/// half entries or packAlphaShade's hue and shades: 3/4 of a step of 1/255, the rest of the bound
/// left to the fp16 alphas.
constexpr float kAlphaRgbBudget = 0.75f / 255.0f;

/// Rgb / Rgba: stored value -> [0, 1] for every colour channel (and alpha).
struct ColourWindow {
    float scale, offset;
    float operator()(float raw) const { return std::clamp(raw * scale + offset, 0.0f, 1.0f); }
};

/// What a frame of a colour or multichannel volume draws with.
struct ColourFrame {
    Interpretation interp = Interpretation::Rgb;
    /// Rgb / Rgba: one, the backend's TF; Multichannel: one per visible channel. passes[0].c
    /// has the geometry (the same for every pass) and the empty-space map (dist) if any.
    std::vector<Pass> passes;
    ColourWindow cw{1, 0};
    bool additive = true;
    /// Multichannel, additive: the passes' colours can sum past 1 in red, green and blue (their
    /// LUTs' largest colours do), so a ray whose sum is full can end (the SIMD lane loop).
    bool canFill = false;
    int channels = 1;  ///< C, the volume's
    /// Rgba where every ray has one step (s.lutStep > 0): correctAlpha of the windowed A over
    /// [0, 1] in kLut entries (packAlphaPairs), which the SIMD loop lerps where A is at most
    /// kSteepA (above it the table's lerp is off by up to 1.7/255 for steps under one unit, and
    /// the loop computes pow()).
    std::vector<uint32_t> alphaOfA;
    /// Rgba composite in perspective (a step per ray): the same per step length (stepTables of
    /// the opacity a over one unit at a), alphaOfA for each ray from the table of its step;
    /// aStepPairs nullptr where there are none (pow() per sample).
    StepTables aSteps;
    const uint32_t* aStepPairs = nullptr;
    static constexpr float kSteepA = 1.0f - 8.0f / float(kLut - 1);
};

/// The planes a ray crosses: k from kBegin to kEnd, t(k).
struct March {
    float so, sd, j;
    int k, kEnd;
    March(const RayContext& c, const Ray& r)
        : so(glm::dot(c.planeNormal, r.o)), sd(glm::dot(c.planeNormal, r.d)), j(r.jitter) {
        k = int(std::ceil((so + r.tEnter * sd - c.c0) / c.dc - j));
        kEnd = int(std::floor((so + r.tExit * sd - c.c0) / c.dc - j));
    }
    float t(const RayContext& c, int kk) const { return (c.c0 + (float(kk) + j) * c.dc - so) / sd; }
    /// The first plane at or after ray parameter t (where a leap to t lands).
    int planeAt(const RayContext& c, float t) const {
        return int(std::ceil((so + t * sd - c.c0) / c.dc - j));
    }
};

/// The gradient as the kernel's isoColor takes it, of f (raw units) at texel coordinate p.
template <class F>
glm::vec3 gradientAt(const RayContext& c, glm::vec3 p, glm::ivec3 dims, F f) {
    const glm::vec3 g(f(p + glm::vec3(1, 0, 0)) - f(p - glm::vec3(1, 0, 0)),
                      f(p + glm::vec3(0, 1, 0)) - f(p - glm::vec3(0, 1, 0)),
                      f(p + glm::vec3(0, 0, 1)) - f(p - glm::vec3(0, 0, 1)));
    return g * c.gradScale * 0.5f * glm::vec3(dims) * glm::vec3(c.s.texScale) / c.worldScale;
}

/// Rgb / Rgba iso: the luminance surface at texel coordinate p, shaded in the data's colour.
template <class T>
glm::vec4 colourIsoHit(const RayContext& c, ColourWindow cw, const Voxels<T>& vol, glm::vec3 p,
                       glm::vec3 d) {
    float h[3];
    vol.template sample<true>(p, 0, 3, h);
    const glm::vec3 g = gradientAt(c, p, {vol.nx, vol.ny, vol.nz},
                                   [&](glm::vec3 q) { return vol.template luminance<true>(q); });
    return glm::vec4(shadeColour(c, g, d, glm::vec3(cw(h[0]), cw(h[1]), cw(h[2]))), 1.0f);
}

/// Multichannel iso: pass P's channel's surface at p, shaded in its TF's iso colour.
template <class T, bool kLinear>
glm::vec4 channelIsoHit(const Pass& P, const Voxels<T>& vol, glm::vec3 p, glm::vec3 d) {
    const int ch = P.channel;
    const glm::vec3 g = gradientAt(P.c, p, {vol.nx, vol.ny, vol.nz},
                                   [&](glm::vec3 q) { return vol.template one<kLinear>(q, ch); });
    return glm::vec4(shadeColour(P.c, g, d, P.c.isoColor), 1.0f);
}

/// Rgb / Rgba MIP: the ray's colour from its sample of largest luminance (best, yMax).
inline glm::vec4 colourMip(const Pass& P, ColourWindow cw, bool rgba, const float* best,
                           float yMax) {
    const glm::vec3 rgb(cw(best[0]), cw(best[1]), cw(best[2]));
    if (rgba) {
        const float a = cw(best[3]);
        return glm::vec4(rgb * a, a);
    }
    return Lut{P.lut.data()}(yMax * P.c.vScale + P.c.vOffset).a > 0 ? glm::vec4(rgb, 1.0f)
                                                                    : glm::vec4(0.0f);
}

/// Multichannel MIP: pass P's colour of its channel's maximum along the ray.
inline glm::vec4 channelMip(const Pass& P, float vMax) {
    const glm::vec4 col = Lut{P.lut.data()}(vMax * P.c.vScale + P.c.vOffset);
    return col.a > 0 ? glm::vec4(glm::vec3(col), 1.0f) : glm::vec4(0.0f);
}

/// The channels' pictures (premultiplied) combined: additive (sum clamped to 1) or max.
inline glm::vec4 combineChannels(const glm::vec4* q, int n, bool additive) {
    glm::vec4 sum(0.0f);
    for (int i = 0; i < n; ++i)
        sum = additive ? glm::min(sum + q[i], glm::vec4(1.0f)) : glm::max(sum, q[i]);
    return sum;
}

/// Block (bx, by) of the frame: every pixel's ray (jittered where the plan says) cast by
/// cast(ray, samples) and laid over target; returns the samples taken.
template <class Cast>
uint64_t drawRays(const RayContext& geo, int bx, int by, FloatImage& target, Cast&& cast) {
    const int x1 = std::min(bx + kBlock, target.width), y1 = std::min(by + kBlock, target.height);
    uint64_t n = 0;
    for (int py = by; py < y1; ++py)
        for (int px = bx; px < x1; ++px) {
            Ray ray = makeRay(geo, float(px) + 0.5f, float(py) + 0.5f);
            if (geo.s.jitter)
                ray.jitter = rayJitter(px + geo.s.jitterOrigin.x, py + geo.s.jitterOrigin.y);
            blendOver(target, px, py, cast(ray, n));
        }
    return n;
}

/// Draws one block of a colour frame with the Highway loop (the widest target the CPU has,
/// chosen at run time): trilinear, level data of at least 2 x 2 x 2 voxels and under 2 GiB.
/// Returns the samples taken (one per visible channel and sample position for Multichannel).
uint64_t drawColourBlockSimd(const ColourFrame& f, const SimdBlock& b, FloatImage& target);

}  // namespace voxwall::render::cpu
