// Shaders.h (private) — GLSL 4.50 sources of the slicer and the ray caster, as raw strings.
//
// Both share kCommon: the texture matrix (object -> texture), classification through the LUT,
// opacity correction and gradient shading. Object space is the volume's [0,1]^3; "volume units"
// scale it per axis so that the longest physical edge is 1 (uWorldScale). Samples lie on planes
// dot(uPlaneNormal, x) = uPlaneC0 + k * uPlaneDc (see RenderParams.h).
#pragma once

#include <string>

namespace voxwall::render::shaders {

// Prefixed by programSource(): "#version 450 core" and "#define uMode <mode>", so that each mode
// is its own program and the per-sample branches on it fold away at compile time.
inline constexpr const char* kCommon = R"glsl(
uniform sampler3D uVolume;
uniform sampler1D uLut;
uniform usampler3D uOccupancy;
uniform mat4 uObjectToClip;
uniform mat4 uClipToObject;
uniform vec3 uTexScale;     // tex = obj * uTexScale + uTexOffset (paper 6.2)
uniform vec3 uTexOffset;
uniform vec3 uBoxMin;       // object-space region drawn: volume and texture overlap
uniform vec3 uBoxMax;
uniform vec3 uWorldScale;   // volume units per object unit
uniform vec3 uPlaneNormal;
uniform float uPlaneC0;
uniform float uPlaneDc;
uniform vec4 uEye;          // object space, homogeneous: w = 0 is orthographic, xyz = forward
uniform vec2 uWindow;       // u = v * x + y, v = sample / sample max
uniform float uOpacityUnit;
uniform float uLutStep;     // > 0: the LUT's alpha is already corrected for this step length
uniform float uIso;         // in v units
uniform vec3 uIsoColor;
uniform vec3 uTexelSize;    // one texel in texture coordinates
uniform vec3 uGridScale;    // object -> empty-space cell coordinates
uniform ivec3 uGridSize;
uniform int uSkip;          // empty-space skipping on
uniform float uOpaque;      // early ray termination threshold (> 1: off)

const float kLutSize = 1024.0;

float sampleValue(vec3 obj) { return texture(uVolume, obj * uTexScale + uTexOffset).r; }

vec4 classify(float v) {
    float u = clamp(v * uWindow.x + uWindow.y, 0.0, 1.0);
    return texture(uLut, (u * (kLutSize - 1.0) + 0.5) / kLutSize);
}

// Opacity of one sample standing for `len` volume units of material.
// (Orthographic views have one step length for every ray: the LUT is then corrected once on the
// CPU instead of a pow() per sample.)
float correctAlpha(float a, float len) {
    return uLutStep > 0.0 ? a : 1.0 - pow(max(1.0 - a, 0.0), len / uOpacityUnit);
}

// Object-space direction of the ray through obj, pointing away from the viewer.
vec3 rayDir(vec3 obj) { return uEye.w == 0.0 ? uEye.xyz : obj - uEye.xyz / uEye.w; }

// Distance in volume units between two neighbouring planes along direction d.
float stepLength(vec3 d) { return uPlaneDc * length(d * uWorldScale) / dot(uPlaneNormal, d); }

// Blinn-Phong with a headlight; the normal is the value gradient, taken in volume units.
vec3 shade(vec3 obj, vec3 d, vec3 color) {
    vec3 t = obj * uTexScale + uTexOffset;
    vec3 g = vec3(texture(uVolume, t + vec3(uTexelSize.x, 0, 0)).r - texture(uVolume, t - vec3(uTexelSize.x, 0, 0)).r,
                  texture(uVolume, t + vec3(0, uTexelSize.y, 0)).r - texture(uVolume, t - vec3(0, uTexelSize.y, 0)).r,
                  texture(uVolume, t + vec3(0, 0, uTexelSize.z)).r - texture(uVolume, t - vec3(0, 0, uTexelSize.z)).r);
    g = g / (2.0 * uTexelSize) * uTexScale / uWorldScale;
    vec3 v = -normalize(d * uWorldScale);
    if (dot(g, g) < 1e-12) return color * 0.6;
    vec3 n = -normalize(g);
    float diffuse = abs(dot(n, v));
    float specular = pow(diffuse, 40.0);
    return color * (0.2 + 0.8 * diffuse) + vec3(0.25 * specular);
}
)glsl";

inline constexpr const char* kSliceVertex = R"glsl(
#version 450 core
uniform mat4 uObjectToClip;
layout(location = 0) in vec3 aObj;
out vec3 vObj;
void main() {
    vObj = aObj;
    gl_Position = uObjectToClip * vec4(aObj, 1.0);
}
)glsl";

// Premultiplied "over", drawn back to front; MIP writes v under GL_MAX blending and is resolved.
inline constexpr const char* kSliceFragment = R"glsl(
in vec3 vObj;
out vec4 oColor;
void main() {
    float v = sampleValue(vObj);
    if (uMode == 1) { oColor = vec4(v); return; }
    vec3 d = rayDir(vObj);
    if (uMode == 2) {
        if (v < uIso) discard;
        oColor = vec4(shade(vObj, d, uIsoColor), 1.0);
        return;
    }
    vec4 c = classify(v);
    if (c.a <= 0.0) discard;
    float a = correctAlpha(c.a, stepLength(d));
    oColor = vec4(c.rgb * a, a);
}
)glsl";

inline constexpr const char* kFullscreenVertex = R"glsl(
#version 450 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)glsl";

// MIP result of the slicer: the colour of the largest value, opaque where the TF shows it.
inline constexpr const char* kMipResolveFragment = R"glsl(
uniform sampler2D uMip;
out vec4 oColor;
void main() {
    float v = texelFetch(uMip, ivec2(gl_FragCoord.xy), 0).r;
    vec4 c = classify(v);
    oColor = c.a > 0.0 ? vec4(c.rgb, 1.0) : vec4(0.0);
}
)glsl";

inline constexpr const char* kRaycastFragment = R"glsl(
uniform vec2 uViewport;
uniform int uJitter;
uniform ivec2 uJitterOrigin;  // the tile's bottom-left pixel on the wall canvas
out vec4 oColor;

// Ray parameter where the ray leaves empty-space cell `cell`.
float cellExit(vec3 o, vec3 d, ivec3 cell) {
    vec3 lo = vec3(cell) / uGridScale, hi = vec3(cell + 1) / uGridScale;
    vec3 t = (mix(lo, hi, step(0.0, d)) - o) / d;
    return min(min(t.x, t.y), t.z);
}

// Where a pixel's ray starts, as a fraction of a plane step: a hash of the pixel (fixed seed),
// so that neighbouring rays sample different depths (no wood-grain rings) and images reproduce.
// The same function as rayJitter() in Sampling.h, bit for bit.
float rayJitter(ivec2 p) {
    uint x = (uint(p.x) | (uint(p.y) << 16)) ^ 0x9e3779b9u;
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return float(x >> 8) * (1.0 / 16777216.0);
}

void main() {
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    float j = uJitter != 0 ? rayJitter(ivec2(gl_FragCoord.xy) + uJitterOrigin) : 0.0;
    vec4 a = uClipToObject * vec4(ndc, -1.0, 1.0);
    vec4 b = uClipToObject * vec4(ndc, 1.0, 1.0);
    vec3 o = a.xyz / a.w;
    vec3 d = b.xyz / b.w - o;  // t in [0, 1] spans near to far
    d = mix(d, vec3(1e-9), lessThan(abs(d), vec3(1e-9)));
    vec3 t0 = (uBoxMin - o) / d, t1 = (uBoxMax - o) / d;
    vec3 tlo = min(t0, t1), thi = max(t0, t1);
    float tEnter = max(max(tlo.x, tlo.y), max(tlo.z, 0.0));
    float tExit = min(min(thi.x, thi.y), min(thi.z, 1.0));
    oColor = vec4(0.0);
    if (tEnter >= tExit) return;

    float so = dot(uPlaneNormal, o), sd = dot(uPlaneNormal, d);
    int k = int(ceil((so + tEnter * sd - uPlaneC0) / uPlaneDc - j));
    int kEnd = int(floor((so + tExit * sd - uPlaneC0) / uPlaneDc - j));
    float len = stepLength(d);
    vec4 acc = vec4(0.0);
    float vMax = 0.0, tPrev = -1.0, vPrev = 0.0;
    ivec3 lastCell = ivec3(-1);  // the occupancy is fetched once per cell, not per sample
    for (int guard = 0; k <= kEnd && guard < 65536; ++guard) {
        float t = (uPlaneC0 + (float(k) + j) * uPlaneDc - so) / sd;
        vec3 x = o + t * d;
        if (uSkip != 0) {
            ivec3 cell = clamp(ivec3(floor(x * uGridScale)), ivec3(0), uGridSize - 1);
            if (cell != lastCell && texelFetch(uOccupancy, cell, 0).r == 0u) {
                float tc = cellExit(o, d, cell);
                k = max(k + 1, int(ceil((so + tc * sd - uPlaneC0) / uPlaneDc - j)));
                tPrev = -1.0;
                continue;
            }
            lastCell = cell;
        }
        float v = sampleValue(x);
        if (uMode == 0) {
            vec4 c = classify(v);
            if (c.a > 0.0) {
                float al = correctAlpha(c.a, len);
                acc += (1.0 - acc.a) * vec4(c.rgb * al, al);
                if (acc.a >= uOpaque) break;
            }
        } else if (uMode == 1) {
            vMax = max(vMax, v);
        } else if (v >= uIso) {
            // Refine the crossing between the previous sample and this one.
            float th = tPrev >= 0.0 && v > vPrev ? mix(tPrev, t, (uIso - vPrev) / (v - vPrev)) : t;
            acc = vec4(shade(o + th * d, d, uIsoColor), 1.0);
            break;
        }
        tPrev = t;
        vPrev = v;
        ++k;
    }
    if (uMode == 1) {
        vec4 c = classify(vMax);
        acc = c.a > 0.0 ? vec4(c.rgb, 1.0) : vec4(0.0);
    }
    oColor = acc;
}
)glsl";

inline std::string programSource(int mode, const char* body) {
    return "#version 450 core\n#define uMode " + std::to_string(mode) + "\n" + kCommon + body;
}

}  // namespace voxwall::render::shaders
