// voxwall/render/Sampling.h — where a tile's samples lie and how they are classified: the plan
// that both backends (the GL slicer and ray caster, the CPU ray caster) draw from, so that they
// sample the same planes and agree pixel for pixel up to float rounding.
//
// Object space is the volume's [0,1]^3. A level volume is placed in it by its normalized corners
// p, q (VolumeTexture.h); texture coordinates are tex = obj * texScale + texOffset, texel centres
// at (i + 0.5) / n. Samples lie on the planes dot(planeNormal, x) = planeC0 + k * planeDc
// (RenderParams.h). Sample values v are normalized to [0, 1] by the sample type's maximum, and
// u = v * window.x + window.y indexes the transfer function.
#pragma once

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

/// What is known about the volume as a whole.
struct VolumeInfo {
    Vec3i dims;  ///< level-0 voxels
    glm::dvec3 spacing{1.0};
    SampleType sampleType = SampleType::UInt8;
    std::array<double, 2> valueRange{0, 255};  ///< stored values; the default window
    int channels = 1;                          ///< samples per voxel, interleaved (Channels.h)
};

/// A level volume's place in object space: its sample type, voxel dims and normalized corners.
struct LevelPlacement {
    SampleType sampleType = SampleType::UInt8;
    Vec3i dims;
    glm::dvec3 p{0.0}, q{1.0};
};

/// The level-`level` voxel box `box` of a volume whose level-0 size is volumeDims.
LevelPlacement placeLevel(SampleType type, int level, const Box3i& box, Vec3i volumeDims);

/// The TF's window, or the volume's value range (widened to one value where it is flat).
std::array<double, 2> windowOf(const VolumeInfo& volume, const TransferFunction& tf);
/// Volume units per object unit: dims * spacing over its largest component.
glm::dvec3 worldScaleOf(const VolumeInfo& volume);
/// Iso value as a fraction of the sample maximum: params.iso, else the TF's half-opacity point.
double isoValueOf(const VolumeInfo& volume, const TransferFunction& tf, const RenderParams& params);

/// Everything one tile draw needs, independent of the backend.
struct Sampling {
    glm::dmat4 objectToClip{1.0}, clipToObject{1.0};
    glm::dvec3 texScale{1.0}, texOffset{0.0}, texelSize{0.0};
    glm::dvec3 boxMin{0.0}, boxMax{1.0};  ///< object-space region drawn: volume and level overlap
    glm::dvec3 worldScale{1.0};
    glm::dvec3 planeNormal{0, 0, 1};
    double planeC0 = 0, planeDc = 1;
    glm::dvec4 eye{0, 0, 1, 0};  ///< homogeneous: w = 0 orthographic (xyz = forward), else a point
    bool perspective = false;
    glm::dvec2 window{1, 0};
    double opacityUnit = 1.0 / 256;
    Mode mode = Mode::Composite;
    double iso = 0.5;
    glm::dvec3 isoColor{1.0};
    double opaque = 2.0;  ///< early ray termination threshold (> 1: off)
    /// > 0: every ray has this step (orthographic composite): the LUT's alpha is corrected once.
    double lutStep = 0;
    // Empty-space skipping (set by the caller that has a map): object -> cell coordinates.
    glm::dvec3 gridScale{1.0};
    glm::ivec3 gridSize{1};
    bool skip = false;
    /// Rays start at rayJitter() of their canvas pixel, pixel + jitterOrigin (the ray caster
    /// with RenderParams::jitter; slices lie on the planes).
    bool jitter = false;
    glm::ivec2 jitterOrigin{0};
    int width = 1, height = 1;
};

/// Where the ray through pixel (px, py) (counted from the bottom left, as gl_FragCoord) starts,
/// as a fraction in [0, 1) of a plane step: samples lie on the planes planeC0 + (k + jitter) *
/// planeDc. A hash of the pixel with a fixed seed, the same in the GL ray caster's shader
/// (Shaders.h) bit for bit: neighbouring rays sample different depths, so the plane stack does
/// not show as rings, and every image reproduces.
inline float rayJitter(int px, int py) {
    uint32_t x = (uint32_t(px) | (uint32_t(py) << 16)) ^ 0x9e3779b9u;
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return float(x >> 8) * (1.0f / 16777216.0f);
}

/// The plan of one tile draw of `level` seen through objectToClip into a width x height target.
Sampling planSampling(const VolumeInfo& volume, const TransferFunction& tf,
                      const LevelPlacement& level, const glm::dmat4& objectToClip,
                      const RenderParams& params, int width, int height);

/// The TF's table with alpha corrected for a step of `len` volume units:
/// a' = 1 - (1 - a)^(len / opacityUnit).
std::vector<std::array<float, 4>> correctedLut(const TransferFunction& tf, double len,
                                               double opacityUnit);

}  // namespace voxwall::render
