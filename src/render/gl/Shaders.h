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

// The ray casters' pixel ray (both fragments: programSource / colourProgramSource put it after
// kCommon).
inline constexpr const char* kPixelRay = R"glsl(
uniform vec2 uViewport;
uniform int uJitter;
uniform ivec2 uJitterOrigin;  // the tile's bottom-left pixel on the wall canvas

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

// This fragment's ray: origin o, direction d (t in [0, 1] spans near to far), its jitter j, and
// the planes k..kEnd it samples inside the box (so, sd: the plane coordinate along it); false
// where it misses the box.
bool pixelRay(out vec3 o, out vec3 d, out float j, out float so, out float sd, out int k,
              out int kEnd) {
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    j = uJitter != 0 ? rayJitter(ivec2(gl_FragCoord.xy) + uJitterOrigin) : 0.0;
    vec4 a = uClipToObject * vec4(ndc, -1.0, 1.0);
    vec4 b = uClipToObject * vec4(ndc, 1.0, 1.0);
    o = a.xyz / a.w;
    d = b.xyz / b.w - o;
    d = mix(d, vec3(1e-9), lessThan(abs(d), vec3(1e-9)));
    vec3 t0 = (uBoxMin - o) / d, t1 = (uBoxMax - o) / d;
    vec3 tlo = min(t0, t1), thi = max(t0, t1);
    float tEnter = max(max(tlo.x, tlo.y), max(tlo.z, 0.0));
    float tExit = min(min(thi.x, thi.y), min(thi.z, 1.0));
    so = dot(uPlaneNormal, o);
    sd = dot(uPlaneNormal, d);
    k = int(ceil((so + tEnter * sd - uPlaneC0) / uPlaneDc - j));
    kEnd = int(floor((so + tExit * sd - uPlaneC0) / uPlaneDc - j));
    return tEnter < tExit;
}
)glsl";

inline constexpr const char* kRaycastFragment = R"glsl(
out vec4 oColor;

// Ray parameter where the ray leaves empty-space cell `cell`.
float cellExit(vec3 o, vec3 d, ivec3 cell) {
    vec3 lo = vec3(cell) / uGridScale, hi = vec3(cell + 1) / uGridScale;
    vec3 t = (mix(lo, hi, step(0.0, d)) - o) / d;
    return min(min(t.x, t.y), t.z);
}


void main() {
    vec3 o, d;
    float j, so, sd;
    int k, kEnd;
    oColor = vec4(0.0);
    if (!pixelRay(o, d, j, so, sd, k, kEnd)) return;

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

// The ray caster for colour and multi-channel volumes (Channels.h), prefixed by
// colourProgramSource(): "#define uInterp" 0 rgb, 1 rgba, 2 multichannel. Channel c is component
// c % 4 of texture c / 4 (uVolume, uVolume1..3). Rgb / Rgba march once over the colour: its
// colour from the data through uColourWindow, opacity from the LUT over the luminance (rgb) or
// from A (rgba, corrected per sample); MIP keeps the largest luminance, iso shades the data's
// colour on the luminance surface. Multichannel marches each listed channel with its own layer
// of uChLut and window, and combines the premultiplied pictures (additive clamped, or max).
// No empty-space skipping. The CPU loop (CpuRayCasterColour.cpp) is the same in C++.
inline constexpr const char* kRaycastColourFragment = R"glsl(
uniform sampler3D uVolume1;
uniform sampler3D uVolume2;
uniform sampler3D uVolume3;
uniform sampler1DArray uChLut;  // layer c: channel c's table (alpha corrected where uLutStep > 0)
uniform vec2 uColourWindow;     // rgb / rgba: colour = clamp(v * x + y)
uniform int uChCount;           // multichannel: channels marched, uChList[0 .. uChCount)
uniform int uChList[16];
uniform vec2 uChWindow[16];     // channel c: u = v * x + y
uniform float uChIso[16];
uniform vec3 uChIsoColor[16];
uniform int uBlend;             // 0 additive, 1 max
out vec4 oColor;

const vec3 kLum = vec3(0.2126, 0.7152, 0.0722);


vec4 groupAt(vec3 t, int g) {
    return g == 0 ? texture(uVolume, t)
         : g == 1 ? texture(uVolume1, t)
         : g == 2 ? texture(uVolume2, t)
                  : texture(uVolume3, t);
}
float channelAt(vec3 t, int c) { return groupAt(t, c >> 2)[c & 3]; }
float lumAt(vec3 t) { return dot(texture(uVolume, t).rgb, kLum); }
vec3 colourOf(vec3 v) { return clamp(v * uColourWindow.x + uColourWindow.y, 0.0, 1.0); }

// shade() of kCommon for a gradient g of texture differences (central, one texel each way).
vec3 light(vec3 g, vec3 d, vec3 color) {
    g = g / (2.0 * uTexelSize) * uTexScale / uWorldScale;
    vec3 v = -normalize(d * uWorldScale);
    if (dot(g, g) < 1e-12) return color * 0.6;
    vec3 n = -normalize(g);
    float diffuse = abs(dot(n, v));
    float specular = pow(diffuse, 40.0);
    return color * (0.2 + 0.8 * diffuse) + vec3(0.25 * specular);
}
vec3 lumGradient(vec3 t) {
    return vec3(lumAt(t + vec3(uTexelSize.x, 0, 0)) - lumAt(t - vec3(uTexelSize.x, 0, 0)),
                lumAt(t + vec3(0, uTexelSize.y, 0)) - lumAt(t - vec3(0, uTexelSize.y, 0)),
                lumAt(t + vec3(0, 0, uTexelSize.z)) - lumAt(t - vec3(0, 0, uTexelSize.z)));
}
vec3 channelGradient(vec3 t, int c) {
    return vec3(channelAt(t + vec3(uTexelSize.x, 0, 0), c) - channelAt(t - vec3(uTexelSize.x, 0, 0), c),
                channelAt(t + vec3(0, uTexelSize.y, 0), c) - channelAt(t - vec3(0, uTexelSize.y, 0), c),
                channelAt(t + vec3(0, 0, uTexelSize.z), c) - channelAt(t - vec3(0, 0, uTexelSize.z), c));
}

vec4 classifyChannel(float v, int c) {
    float u = clamp(v * uChWindow[c].x + uChWindow[c].y, 0.0, 1.0);
    return texture(uChLut, vec2((u * (kLutSize - 1.0) + 0.5) / kLutSize, float(c)));
}

// Rgb / Rgba: one march over the colour.
vec4 marchColour(vec3 o, vec3 d, float so, float sd, int k, int kEnd, float j, float len) {
    vec4 acc = vec4(0.0);
    vec4 best = vec4(0.0);
    float yMax = 0.0, tPrev = -1.0, yPrev = 0.0;
    for (int guard = 0; k <= kEnd && guard < 65536; ++guard, ++k) {
        float t = (uPlaneC0 + (float(k) + j) * uPlaneDc - so) / sd;
        vec3 tex = (o + t * d) * uTexScale + uTexOffset;
        vec4 v = texture(uVolume, tex);
        float y = dot(v.rgb, kLum);
        if (uMode == 0) {
            float a;
            if (uInterp == 1) {
                a = clamp(v.a * uColourWindow.x + uColourWindow.y, 0.0, 1.0);
                if (a > 0.0) a = 1.0 - pow(max(1.0 - a, 0.0), len / uOpacityUnit);
            } else {
                a = classify(y).a;
                if (a > 0.0) a = correctAlpha(a, len);
            }
            if (a > 0.0) {
                acc += (1.0 - acc.a) * vec4(colourOf(v.rgb) * a, a);
                if (acc.a >= uOpaque) break;
            }
        } else if (uMode == 1) {
            if (y > yMax) { yMax = y; best = v; }
        } else if (y >= uIso) {
            float th = tPrev >= 0.0 && y > yPrev ? mix(tPrev, t, (uIso - yPrev) / (y - yPrev)) : t;
            vec3 th3 = (o + th * d) * uTexScale + uTexOffset;
            return vec4(light(lumGradient(th3), d, colourOf(texture(uVolume, th3).rgb)), 1.0);
        }
        tPrev = t;
        yPrev = y;
    }
    if (uMode == 1) {
        vec3 rgb = colourOf(best.rgb);
        if (uInterp == 1) {
            float a = clamp(best.a * uColourWindow.x + uColourWindow.y, 0.0, 1.0);
            return vec4(rgb * a, a);
        }
        return classify(yMax).a > 0.0 ? vec4(rgb, 1.0) : vec4(0.0);
    }
    return acc;
}

// Multichannel: channel c marched as a grey volume with its own table.
vec4 marchChannel(int c, vec3 o, vec3 d, float so, float sd, int k, int kEnd, float j, float len) {
    vec4 acc = vec4(0.0);
    float vMax = 0.0, tPrev = -1.0, vPrev = 0.0;
    float iso = uChIso[c];
    for (int guard = 0; k <= kEnd && guard < 65536; ++guard, ++k) {
        float t = (uPlaneC0 + (float(k) + j) * uPlaneDc - so) / sd;
        vec3 tex = (o + t * d) * uTexScale + uTexOffset;
        float v = channelAt(tex, c);
        if (uMode == 0) {
            vec4 col = classifyChannel(v, c);
            if (col.a > 0.0) {
                float al = correctAlpha(col.a, len);
                acc += (1.0 - acc.a) * vec4(col.rgb * al, al);
                if (acc.a >= uOpaque) break;
            }
        } else if (uMode == 1) {
            vMax = max(vMax, v);
        } else if (v >= iso) {
            float th = tPrev >= 0.0 && v > vPrev ? mix(tPrev, t, (iso - vPrev) / (v - vPrev)) : t;
            vec3 th3 = (o + th * d) * uTexScale + uTexOffset;
            return vec4(light(channelGradient(th3, c), d, uChIsoColor[c]), 1.0);
        }
        tPrev = t;
        vPrev = v;
    }
    if (uMode == 1) {
        vec4 col = classifyChannel(vMax, c);
        return col.a > 0.0 ? vec4(col.rgb, 1.0) : vec4(0.0);
    }
    return acc;
}

void main() {
    vec3 o, d;
    float j, so, sd;
    int k, kEnd;
    oColor = vec4(0.0);
    if (!pixelRay(o, d, j, so, sd, k, kEnd)) return;
    float len = stepLength(d);
#if uInterp < 2
    oColor = marchColour(o, d, so, sd, k, kEnd, j, len);
#else
    vec4 total = vec4(0.0);
    for (int i = 0; i < uChCount; ++i) {
        vec4 p = marchChannel(uChList[i], o, d, so, sd, k, kEnd, j, len);
        total = uBlend == 0 ? min(total + p, vec4(1.0)) : max(total, p);
    }
    oColor = total;
#endif
}
)glsl";

inline std::string colourProgramSource(int mode, int interp) {
    return "#version 450 core\n#define uMode " + std::to_string(mode) + "\n#define uInterp " +
           std::to_string(interp) + "\n" + kCommon + kPixelRay + kRaycastColourFragment;
}

/// A program's fragment source: the version, the mode, kCommon, then `prelude` (kPixelRay for the
/// ray caster) and `body`.
inline std::string programSource(int mode, const char* body, const char* prelude = "") {
    return "#version 450 core\n#define uMode " + std::to_string(mode) + "\n" + kCommon + prelude +
           body;
}

}  // namespace voxwall::render::shaders
