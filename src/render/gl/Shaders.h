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

// Blinn-Phong with a headlight for the gradient g of texture differences (central, one texel
// each way), taken in volume units.
vec3 light(vec3 g, vec3 d, vec3 color) {
    g = g / (2.0 * uTexelSize) * uTexScale / uWorldScale;
    vec3 v = -normalize(d * uWorldScale);
    if (dot(g, g) < 1e-12) return color * 0.6;
    vec3 n = -normalize(g);
    float diffuse = abs(dot(n, v));
    float specular = pow(diffuse, 40.0);
    return color * (0.2 + 0.8 * diffuse) + vec3(0.25 * specular);
}

// light() with the normal from the value gradient of uVolume's first component.
vec3 shade(vec3 obj, vec3 d, vec3 color) {
    vec3 t = obj * uTexScale + uTexOffset;
    vec3 g = vec3(texture(uVolume, t + vec3(uTexelSize.x, 0, 0)).r - texture(uVolume, t - vec3(uTexelSize.x, 0, 0)).r,
                  texture(uVolume, t + vec3(0, uTexelSize.y, 0)).r - texture(uVolume, t - vec3(0, uTexelSize.y, 0)).r,
                  texture(uVolume, t + vec3(0, 0, uTexelSize.z)).r - texture(uVolume, t - vec3(0, 0, uTexelSize.z)).r);
    return light(g, d, color);
}

// A grey sample through the LUT: straight colour, opacity corrected for `len` (0: invisible).
vec4 tfSample(float v, float len) {
    vec4 c = classify(v);
    c.a = c.a > 0.0 ? correctAlpha(c.a, len) : 0.0;
    return c;
}

// One march down a ray in the frame's mode, the step every ray caster (grey, colour, one
// channel of several) takes per sample: composite accumulates premultiplied colour front to
// back until it is opaque; MIP keeps the largest value and where it was; iso stops at the first
// sample at or above the threshold, the crossing refined between the previous sample and it.
struct March {
    vec4 acc;     // composite: premultiplied colour so far
    float vMax;   // MIP: the largest value so far
    float tAt;    // MIP: where vMax was; iso: the refined crossing; -1: none
    float tPrev;  // the previous sample (-1: none, or a skipped stretch before this one)
    float vPrev;
};

March marchBegin() { return March(vec4(0.0), 0.0, -1.0, -1.0, 0.0); }

// The sample at ray parameter t: v is what MIP and iso look at, c its straight colour and
// corrected opacity (composite only). True when the ray is done.
bool marchStep(inout March m, float t, float v, vec4 c, float iso) {
    if (uMode == 0) {
        if (c.a > 0.0) {
            m.acc += (1.0 - m.acc.a) * vec4(c.rgb * c.a, c.a);
            if (m.acc.a >= uOpaque) return true;
        }
    } else if (uMode == 1) {
        if (v > m.vMax) {
            m.vMax = v;
            m.tAt = t;
        }
    } else if (v >= iso) {
        m.tAt = m.tPrev >= 0.0 && v > m.vPrev ? mix(m.tPrev, t, (iso - m.vPrev) / (v - m.vPrev)) : t;
        return true;
    }
    m.tPrev = t;
    m.vPrev = v;
    return false;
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
    vec4 c = tfSample(v, stepLength(d));
    if (c.a <= 0.0) discard;
    oColor = vec4(c.rgb * c.a, c.a);
}
)glsl";

inline constexpr const char* kFullscreenVertex = R"glsl(
#version 450 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)glsl";

// MIP result of the grey slicer: the colour of the largest value (layer 0 of the slicer's
// scratch pictures), opaque where the TF shows it.
inline constexpr const char* kMipResolveFragment = R"glsl(
uniform sampler2DArray uPictures;
out vec4 oColor;
void main() {
    float v = texelFetch(uPictures, ivec3(gl_FragCoord.xy, 0), 0).r;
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

// A fragment's ray: origin o, direction d (t in [0, 1] spans near to far), its jitter j, the
// planes k..kEnd it samples inside the box (so, sd: the plane coordinate along it) and the
// step length in volume units.
struct PixelRay {
    vec3 o, d;
    float j, so, sd, len;
    int k, kEnd;
};

// This fragment's ray; false where it misses the box.
bool pixelRay(out PixelRay r) {
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    r.j = uJitter != 0 ? rayJitter(ivec2(gl_FragCoord.xy) + uJitterOrigin) : 0.0;
    vec4 a = uClipToObject * vec4(ndc, -1.0, 1.0);
    vec4 b = uClipToObject * vec4(ndc, 1.0, 1.0);
    r.o = a.xyz / a.w;
    r.d = b.xyz / b.w - r.o;
    r.d = mix(r.d, vec3(1e-9), lessThan(abs(r.d), vec3(1e-9)));
    vec3 t0 = (uBoxMin - r.o) / r.d, t1 = (uBoxMax - r.o) / r.d;
    vec3 tlo = min(t0, t1), thi = max(t0, t1);
    float tEnter = max(max(tlo.x, tlo.y), max(tlo.z, 0.0));
    float tExit = min(min(thi.x, thi.y), min(thi.z, 1.0));
    r.so = dot(uPlaneNormal, r.o);
    r.sd = dot(uPlaneNormal, r.d);
    r.k = int(ceil((r.so + tEnter * r.sd - uPlaneC0) / uPlaneDc - r.j));
    r.kEnd = int(floor((r.so + tExit * r.sd - uPlaneC0) / uPlaneDc - r.j));
    r.len = stepLength(r.d);
    return tEnter < tExit;
}

// Ray parameter of plane k, and the texture coordinate at ray parameter t.
float planeT(PixelRay r, int k) { return (uPlaneC0 + (float(k) + r.j) * uPlaneDc - r.so) / r.sd; }
vec3 texAt(PixelRay r, float t) { return (r.o + t * r.d) * uTexScale + uTexOffset; }

// Ray parameter where the ray leaves empty-space cell `cell`.
float cellExit(vec3 o, vec3 d, ivec3 cell) {
    vec3 lo = vec3(cell) / uGridScale, hi = vec3(cell + 1) / uGridScale;
    vec3 t = (mix(lo, hi, step(0.0, d)) - o) / d;
    return min(min(t.x, t.y), t.z);
}

// Empty-space leaping, before the sample of plane k at ray parameter t: where the sample's cell
// is empty (uOccupancy 0), k moves to the first plane past the cell and the march forgets its
// previous sample (the next one starts a new segment); true then, and the caller samples
// nothing. The occupancy is fetched once per cell, not per sample (lastCell).
bool leapEmpty(PixelRay r, float t, inout int k, inout ivec3 lastCell, inout March m) {
    if (uSkip == 0) return false;
    ivec3 cell = clamp(ivec3(floor((r.o + t * r.d) * uGridScale)), ivec3(0), uGridSize - 1);
    if (cell == lastCell) return false;
    if (texelFetch(uOccupancy, cell, 0).r == 0u) {
        float tc = cellExit(r.o, r.d, cell);
        k = max(k + 1, int(ceil((r.so + tc * r.sd - uPlaneC0) / uPlaneDc - r.j)));
        m.tPrev = -1.0;
        return true;
    }
    lastCell = cell;
    return false;
}
)glsl";

inline constexpr const char* kRaycastFragment = R"glsl(
out vec4 oColor;

void main() {
    PixelRay r;
    oColor = vec4(0.0);
    if (!pixelRay(r)) return;
    March m = marchBegin();
    ivec3 lastCell = ivec3(-1);
    for (int k = r.k, guard = 0; k <= r.kEnd && guard < 65536; ++guard) {
        float t = planeT(r, k);
        if (leapEmpty(r, t, k, lastCell, m)) continue;
        float v = sampleValue(r.o + t * r.d);
        if (marchStep(m, t, v, uMode == 0 ? tfSample(v, r.len) : vec4(0.0), uIso)) break;
        ++k;
    }
    if (uMode == 1) {
        vec4 c = classify(m.vMax);
        oColor = c.a > 0.0 ? vec4(c.rgb, 1.0) : vec4(0.0);
    } else if (uMode == 2) {
        oColor = m.tAt >= 0.0 ? vec4(shade(r.o + m.tAt * r.d, r.d, uIsoColor), 1.0) : vec4(0.0);
    } else {
        oColor = m.acc;
    }
}
)glsl";

// What a colour or multi-channel volume (Channels.h) adds to kCommon, for the ray caster and
// the slicer alike; prefixed by colourProgramSource() with "#define uInterp" 0 rgb, 1 rgba,
// 2 multichannel. Channel c is component c % 4 of texture c / 4 (uVolume, uVolume1..3). Rgb /
// Rgba: colour from the data through uColourWindow, opacity from the LUT over the luminance
// (rgb) or from A (rgba, corrected per sample); MIP keeps the largest luminance, iso shades the
// data's colour on the luminance surface. Multichannel: each listed channel is drawn as a grey
// volume with its own layer of uChLut and window, and the premultiplied pictures are combined
// (additive clamped, or max). The ray caster leaps the cells the occupancy calls empty for these
// settings (one map for all channels drawn: a cell is visible where any of them is). The CPU
// loop (CpuRayCasterColour.cpp) is the same in C++.
inline constexpr const char* kColourCommon = R"glsl(
uniform sampler3D uVolume1;
uniform sampler3D uVolume2;
uniform sampler3D uVolume3;
uniform sampler1DArray uChLut;  // layer c: channel c's table (alpha corrected where uLutStep > 0)
uniform vec2 uColourWindow;     // rgb / rgba: colour = clamp(v * x + y)
uniform int uChCount;           // multichannel: channels drawn, uChList[0 .. uChCount)
uniform int uChList[16];
uniform vec2 uChWindow[16];     // channel c: u = v * x + y
uniform float uChIso[16];
uniform vec3 uChIsoColor[16];
uniform int uBlend;             // 0 additive, 1 max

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

// Rgb / Rgba sample v (the texture's components): its straight colour and corrected opacity.
vec4 colourSample(vec4 v, float len) {
    float a;
    if (uInterp == 1) {
        a = clamp(v.a * uColourWindow.x + uColourWindow.y, 0.0, 1.0);
        if (a > 0.0) a = 1.0 - pow(max(1.0 - a, 0.0), len / uOpacityUnit);
    } else {
        a = tfSample(dot(v.rgb, kLum), len).a;
    }
    return vec4(colourOf(v.rgb), a);
}
// Rgb / Rgba MIP: the picture of `best`, the sample of largest luminance (0: none above 0).
vec4 colourMip(vec4 best) {
    vec3 rgb = colourOf(best.rgb);
    if (uInterp == 1) {
        float a = clamp(best.a * uColourWindow.x + uColourWindow.y, 0.0, 1.0);
        return vec4(rgb * a, a);
    }
    return classify(dot(best.rgb, kLum)).a > 0.0 ? vec4(rgb, 1.0) : vec4(0.0);
}
// Rgb / Rgba iso: the data's colour, shaded by the luminance gradient at texture point t.
vec4 colourIso(vec3 t, vec3 d) {
    return vec4(light(lumGradient(t), d, colourOf(texture(uVolume, t).rgb)), 1.0);
}

vec4 classifyChannel(float v, int c) {
    float u = clamp(v * uChWindow[c].x + uChWindow[c].y, 0.0, 1.0);
    return texture(uChLut, vec2((u * (kLutSize - 1.0) + 0.5) / kLutSize, float(c)));
}
// Channel c's value v through its own table: straight colour, corrected opacity.
vec4 channelSample(float v, int c, float len) {
    vec4 col = classifyChannel(v, c);
    col.a = col.a > 0.0 ? correctAlpha(col.a, len) : 0.0;
    return col;
}
// Channel c's MIP picture of its largest value.
vec4 channelMip(float vMax, int c) {
    vec4 col = classifyChannel(vMax, c);
    return col.a > 0.0 ? vec4(col.rgb, 1.0) : vec4(0.0);
}
vec4 channelIso(vec3 t, vec3 d, int c) {
    return vec4(light(channelGradient(t, c), d, uChIsoColor[c]), 1.0);
}
// The channels' premultiplied pictures combined: the sum clamped to 1, or the largest.
vec4 blendChannels(vec4 total, vec4 p) { return uBlend == 0 ? min(total + p, vec4(1.0)) : max(total, p); }
)glsl";

// The ray caster for colour and multi-channel volumes, after kColourCommon: Rgb / Rgba march
// once over the colour; Multichannel marches each listed channel and combines the pictures.
inline constexpr const char* kRaycastColourFragment = R"glsl(
out vec4 oColor;

// Rgb / Rgba: one march over the colour.
vec4 marchColour(PixelRay r) {
    March m = marchBegin();
    ivec3 lastCell = ivec3(-1);
    for (int k = r.k, guard = 0; k <= r.kEnd && guard < 65536; ++guard) {
        float t = planeT(r, k);
        if (leapEmpty(r, t, k, lastCell, m)) continue;
        vec4 v = texture(uVolume, texAt(r, t));
        if (marchStep(m, t, dot(v.rgb, kLum), uMode == 0 ? colourSample(v, r.len) : vec4(0.0), uIso))
            break;
        ++k;
    }
    if (uMode == 1) return colourMip(m.tAt >= 0.0 ? texture(uVolume, texAt(r, m.tAt)) : vec4(0.0));
    if (uMode == 2) return m.tAt >= 0.0 ? colourIso(texAt(r, m.tAt), r.d) : vec4(0.0);
    return m.acc;
}

// Multichannel: channel c marched as a grey volume with its own table.
vec4 marchChannel(PixelRay r, int c) {
    March m = marchBegin();
    ivec3 lastCell = ivec3(-1);
    for (int k = r.k, guard = 0; k <= r.kEnd && guard < 65536; ++guard) {
        float t = planeT(r, k);
        if (leapEmpty(r, t, k, lastCell, m)) continue;
        float v = channelAt(texAt(r, t), c);
        if (marchStep(m, t, v, uMode == 0 ? channelSample(v, c, r.len) : vec4(0.0), uChIso[c]))
            break;
        ++k;
    }
    if (uMode == 1) return channelMip(m.vMax, c);
    if (uMode == 2) return m.tAt >= 0.0 ? channelIso(texAt(r, m.tAt), r.d, c) : vec4(0.0);
    return m.acc;
}

void main() {
    PixelRay r;
    oColor = vec4(0.0);
    if (!pixelRay(r)) return;
#if uInterp < 2
    oColor = marchColour(r);
#else
    vec4 total = vec4(0.0);
    for (int i = 0; i < uChCount; ++i) total = blendChannels(total, marchChannel(r, uChList[i]));
    oColor = total;
#endif
}
)glsl";

// The slicer for colour and multi-channel volumes, after kColourCommon: each fragment is one
// sample on one plane, blended back to front by the fixed function. Rgb / Rgba composite and
// iso blend "over" into the target like the grey slicer; Rgb / Rgba MIP write the sample with
// depth 1 - luminance into a scratch picture under a depth test, so that the brightest sample
// of each pixel stays (the nearest of equals: drawn last, GL_LEQUAL), and kSliceResolveFragment
// classifies it. Multichannel writes one picture per channel (up to 8 draw buffers a pass,
// layers uChFirst .. of the scratch pictures), blended per channel ("over", or GL_MAX of the
// value for MIP); kSliceResolveFragment combines them as the ray caster does.
inline constexpr const char* kSliceColourFragment = R"glsl(
in vec3 vObj;
#if uInterp < 2
out vec4 oColor;
#else
layout(location = 0) out vec4 oCh[8];
uniform int uChFirst;  // this pass draws channels uChList[uChFirst .. uChFirst + uChPass)
uniform int uChPass;

// Channel c's contribution of this sample to its own picture.
vec4 channelSlice(int c, vec3 t, vec3 d) {
    float v = channelAt(t, c);
    if (uMode == 1) return vec4(v);
    if (uMode == 2) return v >= uChIso[c] ? channelIso(t, d, c) : vec4(0.0);
    vec4 s = channelSample(v, c, stepLength(d));
    return vec4(s.rgb * s.a, s.a);
}
#endif

void main() {
    vec3 t = vObj * uTexScale + uTexOffset;
    vec3 d = rayDir(vObj);
#if uInterp < 2
    vec4 v = texture(uVolume, t);
    float y = dot(v.rgb, kLum);
    if (uMode == 1) {
        if (y <= 0.0) discard;
        gl_FragDepth = 1.0 - y;
        oColor = v;
    } else if (uMode == 2) {
        if (y < uIso) discard;
        oColor = colourIso(t, d);
    } else {
        vec4 c = colourSample(v, stepLength(d));
        if (c.a <= 0.0) discard;
        oColor = vec4(c.rgb * c.a, c.a);
    }
#else
    // Fragment outputs take constant indices only: one line per draw buffer.
#define CHANNEL_OUT(i) if (uChPass > i) oCh[i] = channelSlice(uChList[uChFirst + i], t, d);
    CHANNEL_OUT(0) CHANNEL_OUT(1) CHANNEL_OUT(2) CHANNEL_OUT(3)
    CHANNEL_OUT(4) CHANNEL_OUT(5) CHANNEL_OUT(6) CHANNEL_OUT(7)
#endif
}
)glsl";

// The colour slicer's result, from its scratch pictures (layer i: channel uChList[i]), over the
// target: Rgb / Rgba MIP classify the brightest sample; Multichannel combines the channels'
// pictures (classifying each one's largest value first for MIP).
inline constexpr const char* kSliceResolveFragment = R"glsl(
uniform sampler2DArray uPictures;
out vec4 oColor;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
#if uInterp < 2
    oColor = colourMip(texelFetch(uPictures, ivec3(p, 0), 0));
#else
    vec4 total = vec4(0.0);
    for (int i = 0; i < uChCount; ++i) {
        vec4 q = texelFetch(uPictures, ivec3(p, i), 0);
        total = blendChannels(total, uMode == 1 ? channelMip(q.r, uChList[i]) : q);
    }
    oColor = total;
#endif
}
)glsl";

/// A colour program's fragment source: version, mode, interpretation, kCommon, kColourCommon,
/// then `prelude` (kPixelRay for the ray caster) and `body`.
inline std::string colourProgramSource(int mode, int interp, const char* body,
                                       const char* prelude = "") {
    return "#version 450 core\n#define uMode " + std::to_string(mode) + "\n#define uInterp " +
           std::to_string(interp) + "\n" + kCommon + kColourCommon + prelude + body;
}

/// A program's fragment source: the version, the mode, kCommon, then `prelude` (kPixelRay for the
/// ray caster) and `body`.
inline std::string programSource(int mode, const char* body, const char* prelude = "") {
    return "#version 450 core\n#define uMode " + std::to_string(mode) + "\n" + kCommon + prelude +
           body;
}

}  // namespace voxwall::render::shaders
