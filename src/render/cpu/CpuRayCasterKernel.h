// CpuRayCasterKernel.h — what the CPU ray caster's scalar loop (CpuRayCaster.cpp) and its
// Highway loop (CpuRayCasterSimd.cpp) share: the volume and LUT readers, the per-tile context,
// the ray set-up and the scalar per-ray march (the GL shader's loop, Shaders.h kRaycastFragment).
// Private to the render module.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/render/Image.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/cpu/CellMap.h"

namespace voxwall::render::cpu {

constexpr int kBlock = 16;  // pixels per block edge: a block is one work item
constexpr int kLut = TransferFunction::kLutSize;

/// The samples of one level volume, read with GL's texture conventions in texel coordinates
/// (texel centre i at coordinate i; clamp to edge).
template <class T>
struct Texels {
    const T* data;
    int nx, ny, nz;
    size_t sy, sz;

    float at(int x, int y, int z) const {
        return float(data[size_t(x) + size_t(y) * sy + size_t(z) * sz]);
    }

    // Clamping with min/max (not std::clamp, not floor: both compile to branches or libm calls
    // without SSE4.1) keeps the per-sample code branch-free; coordinates are >= 0 after the
    // clamp, so truncation is floor.
    static float clampTo(float v, int n) { return std::min(std::max(v, 0.0f), float(n - 1)); }

    float nearest(glm::vec3 s) const {
        const int x = int(clampTo(s.x + 0.5f, nx)), y = int(clampTo(s.y + 0.5f, ny));
        const int z = int(clampTo(s.z + 0.5f, nz));
        return at(x, y, z);
    }

    float linear(glm::vec3 s) const {
        const float x = clampTo(s.x, nx), y = clampTo(s.y, ny), z = clampTo(s.z, nz);
        const int x0 = int(x), y0 = int(y), z0 = int(z);
        const float fx = x - float(x0), fy = y - float(y0), fz = z - float(z0);
        const size_t dx = x0 + 1 < nx ? 1 : 0, dy = y0 + 1 < ny ? sy : 0, dz = z0 + 1 < nz ? sz : 0;
        const T* p = data + size_t(x0) + size_t(y0) * sy + size_t(z0) * sz;
        const float c00 = float(p[0]) + fx * (float(p[dx]) - float(p[0]));
        const float c10 = float(p[dy]) + fx * (float(p[dy + dx]) - float(p[dy]));
        const float c01 = float(p[dz]) + fx * (float(p[dz + dx]) - float(p[dz]));
        const float c11 = float(p[dz + dy]) + fx * (float(p[dz + dy + dx]) - float(p[dz + dy]));
        const float c0 = c00 + fy * (c10 - c00);
        const float c1 = c01 + fy * (c11 - c01);
        return c0 + fz * (c1 - c0);
    }

    template <bool kLinear>
    float sample(glm::vec3 s) const {
        if constexpr (kLinear)
            return linear(s);
        else
            return nearest(s);
    }
};

/// The LUT as GL reads it: u in [0, 1] at entry u * (kLut - 1), linear between entries.
/// `alpha`, where set, replaces the table's alpha (one corrected for a step length).
struct Lut {
    const std::array<float, 4>* e = nullptr;
    const float* alpha = nullptr;
    glm::vec4 operator()(float u) const {
        const float f = std::clamp(u, 0.0f, 1.0f) * float(kLut - 1);
        const int i = std::min(int(f), kLut - 2);
        const float w = f - float(i);
        const auto& a = e[i];
        const auto& b = e[i + 1];
        const float al =
            alpha ? alpha[i] + w * (alpha[i + 1] - alpha[i]) : a[3] + w * (b[3] - a[3]);
        return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]), al};
    }
};

/// Perspective composite: the step differs from ray to ray, so instead of a pow() per sample
/// (the GL shader's way) rays take alpha from one of `count` tables corrected for steps on a
/// geometric grid of ratio 1 + kStepRatio from `lo`: the nearest is within kStepRatio / 2 of the
/// ray's own step, which changes a ray's opacity by less than 0.37 * kStepRatio / 2 (< 0.05/255).
constexpr double kStepRatio = 1e-3;
constexpr int kMaxStepTables = 1024;  // 4 MB of tables at most; past that, pow() per sample

struct StepTables {
    int binLo = 0;  ///< table b is for the step exp(b * log1p(kStepRatio)) (a grid for all tiles)
    int count = 0;
    const float* alphas = nullptr;  ///< count x kLut, for bins binLo ... binLo + count - 1
    static int binOf(double len) {
        return int(std::lround(std::log(len) / std::log1p(kStepRatio)));
    }
    /// The table for a step of `len` volume units, or nullptr outside the tables held.
    const float* find(float len) const {
        if (count == 0 || !(len > 0)) return nullptr;
        const int bin = binOf(double(len)) - binLo;
        if (!(bin >= 0 && bin < count)) return nullptr;
        return alphas + size_t(bin) * kLut;
    }
};

struct RayContext;

/// The step tables for this view (StepTables) of an alpha table (entry i's opacity over one unit
/// at alpha[i * stride], kLut entries): steps sampled over a 9 x 9 grid of rays, widened by 1%
/// for the rays between; tables built into `storage`, and as fp16 pairs (packAlphaPairs) into
/// `pairs` (reused while the key holds; a new range builds only the bins it adds). None (count
/// 0) for a degenerate view or more than kMaxStepTables bins.
StepTables stepTables(const RayContext& c, const float* alpha, int stride, ThreadPool& pool,
                      std::vector<float>& storage, std::vector<uint32_t>& pairs,
                      std::array<double, 3>& key);

/// Everything the per-ray loop reads, in float as the GL shader has it.
struct RayContext {
    Sampling s;
    glm::vec3 texA, texB;  ///< texel coordinate of object point x: x * texA + texB
    glm::vec3 boxMin, boxMax, worldScale, planeNormal, isoColor;
    float c0, dc, opaque, opacityUnit, vScale, vOffset, isoRaw, gradScale;
    /// Empty-space leaping (CellMap::distances): per cell of kCellEdge^3 level voxels (cell of
    /// texel coordinate p: floor(p / kCellEdge) after GL's clamp), D for an empty cell (the
    /// cells within D - 1 of it are empty) or 0x80 | R for a visible one (the cells within
    /// R - 1 are visible), gridSize cells x fastest, then 3 readable bytes more (the SIMD loop
    /// reads 4 bytes per cell). A ray reads the map again only when it leaves that cube.
    /// nullptr: no skipping.
    const uint8_t* dist = nullptr;
    glm::ivec3 gridSize{0};
    Lut lut;  ///< corrected for lutStep where lutStep > 0
    StepTables steps;
    /// lut's colours packed for the SIMD block loop, entries i and i + 1 in one 64-bit word
    /// (packRgb; CpuRayCaster always sets it).
    const uint64_t* rgb = nullptr;
    /// The composite's alpha tables (the corrected LUT's where s.lutStep > 0, else the step
    /// tables, in their order) as pairs of neighbouring entries in fp16 (packAlphaPairs), so the
    /// SIMD loop reads both entries a sample lerps between with one gather.
    const uint32_t* alphaPairs = nullptr;
};

/// Colour bits of packRgb: red and green 11, blue 10 (steps of 1/2047 and 1/1023: the colour
/// of a sample changes by at most 0.12/255).
constexpr int kRgbBits[3] = {11, 11, 10};

/// Per LUT entry i a 64-bit word: entry i's red, green and blue rounded to kRgbBits (red lowest)
/// in the low 32 bits, entry i + 1's (the last entry's again at the end) in the high 32, so that
/// the SIMD loop reads the two colours a sample lerps between with one 64-bit gather per lane
/// (for 16 lanes two 8-lane gathers of 64 bits, 11 cycles on the Zen 4 here, against two 16-lane
/// gathers of 32 bits, 18 cycles: bench/gather_cost.sh).
inline std::vector<uint64_t> packRgb(const std::array<float, 4>* lut) {
    std::vector<uint32_t> one(kLut);
    for (int i = 0; i < kLut; ++i) {
        uint32_t w = 0;
        for (int ch = 0, shift = 0; ch < 3; shift += kRgbBits[ch], ++ch) {
            const float top = float((1u << kRgbBits[ch]) - 1);
            w |= uint32_t(std::lround(std::clamp(lut[i][size_t(ch)], 0.0f, 1.0f) * top)) << shift;
        }
        one[size_t(i)] = w;
    }
    std::vector<uint64_t> out(kLut);
    for (int i = 0; i < kLut; ++i)
        out[size_t(i)] = uint64_t(one[size_t(i)]) | uint64_t(one[size_t(std::min(i + 1, kLut - 1))])
                                                        << 32;
    return out;
}

/// f (finite, >= 0) as an IEEE fp16, rounded to nearest even (alphas: relative error 2^-11).
inline uint16_t halfOf(float f) {
    uint32_t x;
    std::memcpy(&x, &f, 4);
    const int e = int((x >> 23) & 0xff) - 127 + 15;
    uint32_t m = x & 0x7fffff;
    if (e >= 31) return 0x7c00;
    if (e <= 0) {  // a subnormal fp16 (or zero)
        if (e < -10) return 0;
        m |= 0x800000;
        const int shift = 14 - e;
        uint32_t h = m >> shift;
        const uint32_t rem = m & ((1u << shift) - 1), half = 1u << (shift - 1);
        if (rem > half || (rem == half && (h & 1))) ++h;
        return uint16_t(h);
    }
    uint32_t h = (uint32_t(e) << 10) | (m >> 13);
    const uint32_t rem = m & 0x1fff;
    if (rem > 0x1000 || (rem == 0x1000 && (h & 1))) ++h;  // a carry moves into the exponent
    return uint16_t(h);
}

/// One kLut-entry alpha table (entry i at a[i * stride]) as kLut words: entry i in the low 16
/// bits, entry i + 1 (the last entry again at the end) in the high 16, both fp16.
inline void packAlphaPairs(const float* a, int stride, uint32_t* out) {
    for (int i = 0; i < kLut; ++i)
        out[i] = uint32_t(halfOf(a[i * stride])) |
                 uint32_t(halfOf(a[std::min(i + 1, kLut - 1) * stride])) << 16;
}

/// Per half LUT entry j (2 kLut words) one 64-bit word: entry j / 2's fp16 alpha pair (`pairs`,
/// packAlphaPairs) in the low 32 bits and, in the high 32 (packRgb's bits), the colour at
/// position j / 2 + 1/4 (j even) or j / 2 + 3/4 (j odd): the middle of the half entry that a
/// sample at weight wt < 1/2 (>= 1/2) lies in. So the SIMD multichannel pass reads a sample's
/// alpha pair and colour with one 64-bit gather (16 elements for 16 lanes, where the alpha pair
/// and packRgb's colour pair took 32). Returns how far that colour is at most from the lerp of
/// entries i and i + 1 (a quarter of the steepest neighbour step plus the rounding).
inline float packAlphaRgb(const std::array<float, 4>* lut, const uint32_t* pairs,
                          std::vector<uint64_t>& out) {
    out.resize(2 * size_t(kLut));
    float bound = 0;
    for (int j = 0; j < 2 * kLut; ++j) {
        const int i = j / 2, i1 = std::min(i + 1, kLut - 1);
        const float w0 = 0.5f * float(j % 2);  // the half entry's weights: w0 .. w0 + 1/2
        uint32_t w = 0;
        for (int ch = 0, shift = 0; ch < 3; shift += kRgbBits[ch], ++ch) {
            const float c0 = lut[i][size_t(ch)], dc = lut[i1][size_t(ch)] - c0;
            const float top = float((1u << kRgbBits[ch]) - 1);
            const long q = std::lround(std::clamp(c0 + (w0 + 0.25f) * dc, 0.0f, 1.0f) * top);
            const float got = float(q) / top;
            bound = std::max(
                {bound, std::abs(got - (c0 + w0 * dc)), std::abs(got - (c0 + (w0 + 0.5f) * dc))});
            w |= uint32_t(q) << shift;
        }
        out[size_t(j)] = uint64_t(pairs[i]) | uint64_t(w) << 32;
    }
    return bound;
}

/// Per LUT entry i one 32-bit word: its fp16 alpha (lut[i][3]) in the low 16 bits and its shade
/// in the high 16, where the LUT's colours are one hue times a shade (a channel drawn in its
/// own colour: pure red, green, blue, magenta, white ...): `hue` the colour of the brightest
/// entry over its largest component, the shade an entry's colour along it in [0, 1] at 16 bits.
/// Neighbouring entries are neighbouring words, so the SIMD multichannel pass reads both entries
/// a sample lerps between, alpha and colour, with one 64-bit read at word i from a table of
/// 4 kB (packAlphaRgb's takes 16 kB; three passes' stay in the first-level cache). Returns how
/// far hue x shade is at most from an entry's colour (what the lerp of two entries is off by).
inline float packAlphaShade(const std::array<float, 4>* lut, std::array<float, 3>& hue,
                            std::vector<uint32_t>& out) {
    int brightest = 0;
    float top = 0;
    for (int i = 0; i < kLut; ++i)
        for (int ch = 0; ch < 3; ++ch)
            if (lut[i][size_t(ch)] > top) top = lut[i][size_t(ch)], brightest = i;
    const float h2 = [&] {
        float n = 0;
        for (int ch = 0; ch < 3; ++ch) {
            hue[size_t(ch)] = top > 0 ? lut[brightest][size_t(ch)] / top : 0.0f;
            n += hue[size_t(ch)] * hue[size_t(ch)];
        }
        return n;
    }();
    out.resize(size_t(kLut));
    float bound = 0;
    for (int i = 0; i < kLut; ++i) {
        float along = 0;  // the colour's projection on the hue
        for (int ch = 0; ch < 3; ++ch) along += lut[i][size_t(ch)] * hue[size_t(ch)];
        const long q = h2 > 0 ? std::lround(std::clamp(along / h2, 0.0f, 1.0f) * 65535.0f) : 0;
        for (int ch = 0; ch < 3; ++ch)
            bound = std::max(
                bound, std::abs(hue[size_t(ch)] * (float(q) / 65535.0f) - lut[i][size_t(ch)]));
        out[size_t(i)] = uint32_t(halfOf(lut[i][3])) | uint32_t(q) << 16;
    }
    return bound;
}

/// The opacity over a step of lenUnits opacity units of a sample whose opacity over one unit is
/// a (the GL shader's correction, pow() per sample).
inline float correctAlpha(float a, float lenUnits) {
    return 1.0f - std::pow(std::max(1.0f - a, 0.0f), lenUnits);
}

/// Premultiplied src over target's pixel (px, py), py counted from the bottom as gl_FragCoord
/// does (images go top-down): GL's (ONE, ONE_MINUS_SRC_ALPHA) blend.
inline void blendOver(FloatImage& target, int px, int py, glm::vec4 src) {
    const int row = target.height - 1 - py;
    float* dst = &target.rgba[(size_t(row) * size_t(target.width) + size_t(px)) * 4];
    const float keep = 1.0f - src.a;
    for (int i = 0; i < 4; ++i) dst[i] = src[i] + keep * dst[i];
}

/// Blinn-Phong with a headlight in `colour` (the GL shader's shading of an iso surface).
inline glm::vec3 shadeColour(const RayContext& c, glm::vec3 g, glm::vec3 d, glm::vec3 colour) {
    const glm::vec3 v = -glm::normalize(d * c.worldScale);
    if (glm::dot(g, g) < 1e-12f) return colour * 0.6f;
    const glm::vec3 n = -glm::normalize(g);
    const float diffuse = std::abs(glm::dot(n, v));
    const float specular = std::pow(diffuse, 40.0f);
    return colour * (0.2f + 0.8f * diffuse) + glm::vec3(0.25f * specular);
}

inline glm::vec3 shade(const RayContext& c, glm::vec3 g, glm::vec3 d) {
    return shadeColour(c, g, d, c.isoColor);
}

constexpr int kCellEdge = CellMap::kEdge;
constexpr float kCellInv = 1.0f / float(kCellEdge);

/// The cell of texel coordinate p (already clamped to the volume, so truncation is floor).
inline glm::ivec3 cellOf(const RayContext& c, glm::vec3 p) {
    return glm::min(glm::ivec3(p * kCellInv), c.gridSize - 1);
}

/// Ray parameter where the ray texO + t texD leaves the cube of cells within r - 1 of `cell`
/// (r >= 1; r = 1: the cell itself).
inline float cubeExit(glm::vec3 texO, glm::vec3 texD, glm::ivec3 cell, int r) {
    const glm::vec3 lo = glm::vec3(cell - (r - 1)) * float(kCellEdge);
    const glm::vec3 hi = glm::vec3(cell + r) * float(kCellEdge);
    const glm::vec3 t = (glm::mix(lo, hi, glm::step(glm::vec3(0.0f), texD)) - texO) / texD;
    return std::min({t.x, t.y, t.z});
}

/// Cell `cell`'s byte in c.dist: D (1..127) for an empty cell, 0x80 | R for a visible one.
inline int cellDistance(const RayContext& c, glm::ivec3 cell) {
    return c.dist[(size_t(cell.z) * size_t(c.gridSize.y) + size_t(cell.y)) * size_t(c.gridSize.x) +
                  size_t(cell.x)];
}

/// The empty-space map at texel point texO + t texD (clamped to the n-voxel volume): tLeave
/// becomes the ray parameter where the ray leaves the cube of cells like the one there (cubeExit);
/// true where that cell is empty (the ray may leap to tLeave).
inline bool emptyAt(const RayContext& c, glm::vec3 texO, glm::vec3 texD, float t, glm::ivec3 n,
                    float& tLeave) {
    const glm::vec3 p = glm::min(glm::max(texO + t * texD, glm::vec3(0.0f)), glm::vec3(n - 1));
    const glm::ivec3 cell = cellOf(c, p);
    const int dist = cellDistance(c, cell);
    tLeave = cubeExit(texO, texD, cell, dist & 0x7f);
    return dist < 0x80;
}

/// Where the iso surface v = iso crosses between the previous sample (tPrev, vPrev; tPrev < 0:
/// none) and this one (t, v >= iso): linear between the two, else t.
inline float isoCrossing(float tPrev, float vPrev, float t, float v, float iso) {
    return tPrev >= 0 && v > vPrev ? tPrev + (t - tPrev) * (iso - vPrev) / (v - vPrev) : t;
}

/// The ray through viewport point (fx, fy) (pixel centres at +0.5), clipped to the drawn box.
struct Ray {
    glm::vec3 o, d;  ///< object space; t in [0, 1] spans near to far
    float tEnter = 0, tExit = 0;
    float jitter = 0;  ///< samples on the planes c0 + (k + jitter) * dc (rayJitter)
    bool hits() const { return tEnter < tExit; }
    /// Volume units between neighbouring planes along the ray.
    float step(const RayContext& c) const {
        return c.dc * glm::length(d * c.worldScale) / glm::dot(c.planeNormal, d);
    }
};

inline Ray makeRay(const RayContext& c, float fx, float fy) {
    const glm::dvec2 ndc(fx / c.s.width * 2.0 - 1.0, fy / c.s.height * 2.0 - 1.0);
    // clipToObject * (ndc, -+1, 1), sharing the ndc terms (the per-ray set-up is a fifth of a
    // frame of short rays: the viewer's fallback tiles).
    const glm::dmat4& m = c.s.clipToObject;
    const glm::dvec4 xy = m[0] * ndc.x + m[1] * ndc.y + m[3];
    const glm::dvec4 a = xy - m[2], b = xy + m[2];
    const glm::dvec3 od = glm::dvec3(a) * (1.0 / a.w);
    glm::dvec3 dd = glm::dvec3(b) * (1.0 / b.w) - od;
    for (int i = 0; i < 3; ++i)
        if (std::abs(dd[i]) < 1e-9) dd[i] = 1e-9;
    Ray r{glm::vec3(od), glm::vec3(dd)};
    const glm::vec3 inv = 1.0f / r.d;
    const glm::vec3 t0 = (c.boxMin - r.o) * inv, t1 = (c.boxMax - r.o) * inv;
    const glm::vec3 tlo = glm::min(t0, t1), thi = glm::max(t0, t1);
    r.tEnter = std::max({tlo.x, tlo.y, tlo.z, 0.0f});
    r.tExit = std::min({thi.x, thi.y, thi.z, 1.0f});
    return r;
}

/// The shaded colour of the iso surface at texel coordinate p (ray direction d).
template <class T, bool kLinear>
glm::vec4 isoColor(const RayContext& c, const Texels<T>& vol, glm::vec3 p, glm::vec3 d) {
    const glm::vec3 g(vol.template sample<kLinear>(p + glm::vec3(1, 0, 0)) -
                          vol.template sample<kLinear>(p - glm::vec3(1, 0, 0)),
                      vol.template sample<kLinear>(p + glm::vec3(0, 1, 0)) -
                          vol.template sample<kLinear>(p - glm::vec3(0, 1, 0)),
                      vol.template sample<kLinear>(p + glm::vec3(0, 0, 1)) -
                          vol.template sample<kLinear>(p - glm::vec3(0, 0, 1)));
    // GL's gradient: normalized values over texture coordinates, in volume units.
    const glm::vec3 gw = g * c.gradScale * 0.5f * glm::vec3(vol.nx, vol.ny, vol.nz) *
                         glm::vec3(c.s.texScale) / c.worldScale;
    return glm::vec4(shade(c, gw, d), 1.0f);
}

/// Marches one ray; premultiplied RGBA.
template <class T, bool kLinear, Mode kMode>
glm::vec4 castRay(const RayContext& c, const Texels<T>& vol, const Ray& ray, uint64_t& samples) {
    if (!ray.hits()) return glm::vec4(0.0f);
    const glm::vec3 o = ray.o, d = ray.d;
    const float tEnter = ray.tEnter, tExit = ray.tExit;
    const float so = glm::dot(c.planeNormal, o), sd = glm::dot(c.planeNormal, d);
    const float j = ray.jitter;
    int k = int(std::ceil((so + tEnter * sd - c.c0) / c.dc - j));
    const int kEnd = int(std::floor((so + tExit * sd - c.c0) / c.dc - j));
    const float len = ray.step(c);
    const float lenUnits = len / c.opacityUnit;
    Lut lut = c.lut;
    bool corrected = c.s.lutStep > 0;
    if constexpr (kMode == Mode::Composite) {
        if (!corrected && (lut.alpha = c.steps.find(len))) corrected = true;
    }
    const glm::vec3 texO = o * c.texA + c.texB, texD = d * c.texA;
    glm::vec4 acc(0.0f);
    float vMax = 0, tPrev = -1, vPrev = 0;
    float tLeave = -1e30f;  // the cell map is read again once t reaches it
    int taken = 0;
    for (int guard = 0; k <= kEnd && guard < 65536; ++guard) {
        const float t = (c.c0 + (float(k) + j) * c.dc - so) / sd;
        if constexpr (kMode != Mode::Mip) {
            if (c.dist && t >= tLeave &&
                emptyAt(c, texO, texD, t, {vol.nx, vol.ny, vol.nz}, tLeave)) {
                // Leap the empty cube, on to the next plane after it.
                k = std::max(k + 1, int(std::ceil((so + tLeave * sd - c.c0) / c.dc - j)));
                tPrev = -1;
                continue;
            }
        }
        const float raw = vol.template sample<kLinear>(texO + t * texD);
        ++taken;
        if constexpr (kMode == Mode::Composite) {
            const glm::vec4 col = lut(raw * c.vScale + c.vOffset);
            if (col.a > 0) {
                const float al = corrected ? col.a : correctAlpha(col.a, lenUnits);
                acc += (1.0f - acc.a) * glm::vec4(glm::vec3(col) * al, al);
                if (acc.a >= c.opaque) break;
            }
        } else if constexpr (kMode == Mode::Mip) {
            vMax = std::max(vMax, raw);
        } else {
            if (raw >= c.isoRaw) {
                const float th = isoCrossing(tPrev, vPrev, t, raw, c.isoRaw);
                acc = isoColor<T, kLinear>(c, vol, texO + th * texD, d);
                break;
            }
        }
        tPrev = t;
        vPrev = raw;
        ++k;
    }
    samples += uint64_t(taken);
    if constexpr (kMode == Mode::Mip) {
        const glm::vec4 col = c.lut(vMax * c.vScale + c.vOffset);
        acc = col.a > 0 ? glm::vec4(glm::vec3(col), 1.0f) : glm::vec4(0.0f);
    }
    return acc;
}

/// One block of the image for the Highway loop (CpuRayCasterSimd.cpp): trilinear only, level
/// data of at least 2 x 2 x 2 samples and under 2 GiB (32-bit gather offsets).
struct SimdBlock {
    const void* data;
    size_t bytes;
    SampleType type;
    int nx, ny, nz;
    int bx, by;  ///< the block's bottom-left pixel
};

/// Draws a frame's blocks with a Highway loop where one applies (trilinear; level data of at
/// least 2 x 2 x 2 samples and under 2 GiB, SimdBlock's bounds): draw(block) for every block,
/// in parallel on pool; taken becomes the sum of what draw returned. False where the Highway
/// loops do not apply (nothing drawn).
template <class Pool, class Draw>
bool drawBlocksSimd(Pool& pool, const RenderParams& params, const LevelPlacement& level,
                    std::span<const std::byte> samples, const FloatImage& target, uint64_t& taken,
                    Draw&& draw) {
    const size_t bytes = samples.size();
    if (!(params.interpolation == Interpolation::Linear && level.dims.x >= 2 && level.dims.y >= 2 &&
          level.dims.z >= 2 && bytes < (size_t(1) << 31)))
        return false;
    const int bw = (target.width + kBlock - 1) / kBlock, bh = (target.height + kBlock - 1) / kBlock;
    std::atomic<uint64_t> total{0};
    pool.parallelFor(size_t(bw) * size_t(bh), [&](size_t i) {
        const SimdBlock b{samples.data(),
                          bytes,
                          level.sampleType,
                          int(level.dims.x),
                          int(level.dims.y),
                          int(level.dims.z),
                          int(i % size_t(bw)) * kBlock,
                          int(i / size_t(bw)) * kBlock};
        total += draw(b);
    });
    taken = total;
    return true;
}

/// Draws one kBlock x kBlock block with the widest Highway target the CPU supports (chosen at
/// run time); returns the samples taken.
uint64_t drawBlockSimd(const RayContext& c, const SimdBlock& b, FloatImage& target);
/// The Highway target drawBlockSimd runs on this CPU ("AVX2", "AVX3", ...).
std::string simdTargetName();

/// The ray context of one pass over a level: the plan in float, classification on raw sample
/// values (u = raw / vmax * window.x + window.y).
inline RayContext contextOf(const Sampling& s, const LevelPlacement& level) {
    RayContext c;
    c.s = s;
    const glm::dvec3 n(level.dims.x, level.dims.y, level.dims.z);
    c.texA = glm::vec3(s.texScale * n);
    c.texB = glm::vec3(s.texOffset * n - 0.5);
    c.boxMin = glm::vec3(s.boxMin);
    c.boxMax = glm::vec3(s.boxMax);
    c.worldScale = glm::vec3(s.worldScale);
    c.planeNormal = glm::vec3(s.planeNormal);
    c.c0 = float(s.planeC0);
    c.dc = float(s.planeDc);
    c.opaque = float(s.opaque);
    c.opacityUnit = float(s.opacityUnit);
    c.isoColor = glm::vec3(s.isoColor);
    const double vmax = sampleMax(level.sampleType);
    c.vScale = float(s.window.x / vmax);
    c.vOffset = float(s.window.y);
    c.isoRaw = float(s.iso * vmax);
    c.gradScale = float(1.0 / vmax);
    return c;
}

/// Calls draw.template operator()<kLinear, kMode>() for params' interpolation and mode: the
/// loops are compiled once per (sampling, mode) pair.
template <class Draw>
void forModes(const RenderParams& params, Draw&& draw) {
    const bool linear = params.interpolation == Interpolation::Linear;
    switch (params.mode) {
        case Mode::Composite:
            linear ? draw.template operator()<true, Mode::Composite>()
                   : draw.template operator()<false, Mode::Composite>();
            break;
        case Mode::Mip:
            linear ? draw.template operator()<true, Mode::Mip>()
                   : draw.template operator()<false, Mode::Mip>();
            break;
        case Mode::Iso:
            linear ? draw.template operator()<true, Mode::Iso>()
                   : draw.template operator()<false, Mode::Iso>();
            break;
    }
}

/// Calls run(const T*) with the samples as uint8_t or uint16_t (the level's sample type).
template <class Run>
void forSampleType(SampleType type, const std::byte* samples, Run&& run) {
    if (type == SampleType::UInt8)
        run(reinterpret_cast<const uint8_t*>(samples));
    else
        run(reinterpret_cast<const uint16_t*>(samples));
}

}  // namespace voxwall::render::cpu
