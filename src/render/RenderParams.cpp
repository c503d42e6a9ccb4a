// RenderParams.cpp — names of methods and modes.
#include "voxwall/render/RenderParams.h"

namespace voxwall::render {

std::optional<Method> parseMethod(std::string_view s) {
    if (s == "slice") return Method::Slice;
    if (s == "raycast") return Method::Raycast;
    return std::nullopt;
}

std::optional<Mode> parseMode(std::string_view s) {
    if (s == "composite") return Mode::Composite;
    if (s == "mip") return Mode::Mip;
    if (s == "iso") return Mode::Iso;
    return std::nullopt;
}

std::string_view methodName(Method m) {
    return m == Method::Slice ? "slice" : "raycast";
}

std::string_view modeName(Mode m) {
    return m == Mode::Composite ? "composite" : m == Mode::Mip ? "mip" : "iso";
}

}  // namespace voxwall::render
