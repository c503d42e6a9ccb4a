// Sampling.cpp — the plane stack, the texture matrix and the classification of one tile draw.
#include "voxwall/render/Sampling.h"

#include <algorithm>
#include <cmath>

#include "voxwall/core/Error.h"

namespace voxwall::render {

LevelPlacement placeLevel(SampleType type, int level, const Box3i& box, Vec3i volumeDims) {
    VOXWALL_CHECK(!box.empty() && level >= 0);
    LevelPlacement l;
    l.sampleType = type;
    l.dims = box.size();
    const double s = double(int64_t{1} << level);
    for (int a = 0; a < 3; ++a) {
        l.p[a] = double(box.lo[a]) * s / double(volumeDims[a]);
        l.q[a] = double(box.hi[a]) * s / double(volumeDims[a]);
    }
    return l;
}

std::array<double, 2> windowOf(const VolumeInfo& volume, const TransferFunction& tf) {
    if (tf.window()) return *tf.window();
    auto r = volume.valueRange;
    if (!(r[1] > r[0])) r = {r[0], r[0] + 1};
    return r;
}

glm::dvec3 worldScaleOf(const VolumeInfo& volume) {
    const glm::dvec3 extent =
        glm::dvec3(volume.dims.x, volume.dims.y, volume.dims.z) * volume.spacing;
    return extent / std::max({extent.x, extent.y, extent.z});
}

double isoValueOf(const VolumeInfo& volume, const TransferFunction& tf,
                  const RenderParams& params) {
    if (params.iso) return *params.iso;
    const auto w = windowOf(volume, tf);
    return (w[0] + tf.halfOpacityPoint() * (w[1] - w[0])) / double(sampleMax(volume.sampleType));
}

std::vector<std::array<float, 4>> correctedLut(const TransferFunction& tf, double len,
                                               double opacityUnit) {
    std::vector<std::array<float, 4>> lut = tf.lut();
    for (auto& e : lut) e[3] = float(1.0 - std::pow(std::max(1.0 - e[3], 0.0), len / opacityUnit));
    return lut;
}

Sampling planSampling(const VolumeInfo& volume, const TransferFunction& tf,
                      const LevelPlacement& level, const glm::dmat4& objectToClip,
                      const RenderParams& params, int width, int height) {
    VOXWALL_CHECK(params.samplesPerVoxel > 0 && params.opacityUnit > 0);
    VOXWALL_CHECK(level.dims.x > 0 && level.dims.y > 0 && level.dims.z > 0);
    Sampling s;
    const glm::dvec3 n(level.dims.x, level.dims.y, level.dims.z);
    s.objectToClip = objectToClip;
    s.clipToObject = glm::inverse(objectToClip);
    s.texScale = 1.0 / (level.q - level.p);
    s.texOffset = -level.p / (level.q - level.p);
    s.texelSize = 1.0 / n;
    s.boxMin = glm::max(level.p, glm::dvec3(0.0));
    s.boxMax = glm::min(level.q, glm::dvec3(1.0));
    s.worldScale = worldScaleOf(volume);

    // Eye: the object-space point (perspective) or direction (orthographic) that clip space
    // sends to infinity along z; the same for every tile of a wall.
    s.eye = s.clipToObject * glm::dvec4(0, 0, 1, 0);
    const glm::dvec4 row2(objectToClip[0][2], objectToClip[1][2], objectToClip[2][2],
                          objectToClip[3][2]);
    const glm::dvec4 row3(objectToClip[0][3], objectToClip[1][3], objectToClip[2][3],
                          objectToClip[3][3]);
    s.perspective = glm::length(glm::dvec3(row3)) > 1e-12 * glm::length(glm::dvec3(row2));
    if (s.perspective) {
        // Planes of constant eye depth: clip w grows with depth.
        s.planeNormal = glm::dvec3(row3);
    } else {
        s.eye.w = 0;
        s.planeNormal = glm::dvec3(row2);  // NDC z grows with depth
        if (glm::dot(s.planeNormal, glm::dvec3(s.eye)) < 0) s.eye = -s.eye;
    }
    // Plane spacing: 1/samplesPerVoxel of this level's smallest voxel edge, in volume units.
    const glm::dvec3 texelWorld = (level.q - level.p) / n * s.worldScale;
    const double step =
        std::min({texelWorld.x, texelWorld.y, texelWorld.z}) / params.samplesPerVoxel;
    s.planeDc = step * glm::length(s.planeNormal / s.worldScale);
    // Anchored at the volume centre, half a step off it, so a stack is symmetric about it.
    s.planeC0 = glm::dot(s.planeNormal, glm::dvec3(0.5)) + 0.5 * s.planeDc;

    const auto w = windowOf(volume, tf);
    const double vmax = sampleMax(level.sampleType);
    s.window = {vmax / (w[1] - w[0]), -w[0] / (w[1] - w[0])};
    s.opacityUnit = params.opacityUnit;
    s.mode = params.mode;
    s.iso = isoValueOf(volume, tf, params);
    {
        const double u = (s.iso * vmax - w[0]) / (w[1] - w[0]);
        const auto c = tf.sample(u);
        s.isoColor = {c[0], c[1], c[2]};
        if (c[0] + c[1] + c[2] < 0.05f) s.isoColor = glm::dvec3(0.9);  // a black TF would hide it
    }
    s.opaque = params.earlyTermination ? RenderParams::kOpaque : 2.0;
    if (!s.perspective && params.mode == Mode::Composite) {
        // Every ray has the same step: correct the table once instead of every sample.
        const glm::dvec3 fwd(s.eye);
        s.lutStep = s.planeDc * glm::length(fwd * s.worldScale) / glm::dot(s.planeNormal, fwd);
    }
    s.jitter = params.jitter && params.method == Method::Raycast;
    s.jitterOrigin = {params.jitterOrigin[0], params.jitterOrigin[1]};
    s.width = width;
    s.height = height;
    return s;
}

}  // namespace voxwall::render
