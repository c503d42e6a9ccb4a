// voxwall/core/Interpretation.h — what a volume's channels are, for every layer that reads them:
// the readers (io), the manifest (store) and the backends (render).
#pragma once

#include <optional>
#include <string_view>

#include "voxwall/core/EnumNames.h"

namespace voxwall {

/// What the channels are: one grey channel, 8-bit colour (R,G,B[,A]), or independent channels
/// (fluorescence microscopy, vector data) each shown in its own colour.
enum class Interpretation { Grey, Rgb, Rgba, Multichannel };

inline constexpr EnumName<Interpretation> kInterpretationNames[] = {
    {Interpretation::Grey, "grey"},
    {Interpretation::Rgb, "rgb"},
    {Interpretation::Rgba, "rgba"},
    {Interpretation::Multichannel, "multichannel"},
};

/// "grey", "rgb", "rgba", "multichannel".
constexpr std::string_view toString(Interpretation i) {
    return enumName(kInterpretationNames, i);
}
/// The inverse of toString; nullopt for anything else.
constexpr std::optional<Interpretation> parseInterpretation(std::string_view name) {
    return enumValue(kInterpretationNames, name);
}

}  // namespace voxwall
