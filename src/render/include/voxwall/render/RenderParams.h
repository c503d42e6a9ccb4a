// voxwall/render/RenderParams.h — how a tile is rendered: method, mode and sampling.
//
// Sampling convention (both methods): samples lie on one stack of view-aligned planes (constant
// eye depth) anchored at the volume's centre, spaced 1/samplesPerVoxel of the rendered level's
// smallest voxel edge. The stack depends only on the view and the level, not on the tile, so
// neighbouring tiles sample identically and join without seams, and the ray caster samples
// where the slicer's planes cut each ray. Lengths are in "volume units": the volume's longest
// physical edge (dims * spacing) is 1. Opacity is corrected per sample for the actual distance
// between planes along that ray: alpha = 1 - (1 - tfAlpha)^(step / opacityUnit).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "voxwall/core/EnumNames.h"

namespace voxwall::render {

enum class Method { Slice, Raycast };
enum class Mode { Composite, Mip, Iso };
enum class Interpolation { Linear, Nearest };

/// The names of methods and modes (core/EnumNames.h), for parse*, *Name and the command line.
inline constexpr EnumName<Method> kMethodNames[] = {{Method::Slice, "slice"},
                                                    {Method::Raycast, "raycast"}};
inline constexpr EnumName<Mode> kModeNames[] = {
    {Mode::Composite, "composite"}, {Mode::Mip, "mip"}, {Mode::Iso, "iso"}};

std::optional<Method> parseMethod(std::string_view s);
std::optional<Mode> parseMode(std::string_view s);
std::string_view methodName(Method m);
std::string_view modeName(Mode m);

struct RenderParams {
    Method method = Method::Raycast;
    Mode mode = Mode::Composite;
    Interpolation interpolation = Interpolation::Linear;
    double samplesPerVoxel = 2.0;      ///< planes per voxel edge of the rendered level
    double opacityUnit = 1.0 / 256.0;  ///< volume units; the TF's alpha is per this length
    /// Iso value as a fraction of the sample type's maximum; nullopt = the TF's half-opacity point.
    std::optional<double> iso;
    bool earlyTermination = true;    ///< ray casting: stop once opacity reaches kOpaque
    bool emptySpaceSkipping = true;  ///< ray casting: jump over cells the TF makes invisible
    /// Ray casting: start each ray at rayJitter() of its pixel on the wall canvas (Sampling.h),
    /// jitterOrigin being the tile's bottom-left pixel there, so that tiles join without seams.
    bool jitter = true;
    std::array<int, 2> jitterOrigin{0, 0};
    std::array<float, 3> background{0, 0, 0};

    /// Above this accumulated opacity a ray stops: the rest changes an 8-bit pixel by < 1/255.
    static constexpr float kOpaque = 0.998f;
};

}  // namespace voxwall::render
