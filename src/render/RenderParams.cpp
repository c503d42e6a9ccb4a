// RenderParams.cpp — names of methods and modes.
#include "voxwall/render/RenderParams.h"

#include "voxwall/core/EnumNames.h"

namespace voxwall::render {

namespace {
constexpr EnumName<Method> kMethods[] = {{Method::Slice, "slice"}, {Method::Raycast, "raycast"}};
constexpr EnumName<Mode> kModes[] = {
    {Mode::Composite, "composite"}, {Mode::Mip, "mip"}, {Mode::Iso, "iso"}};
}  // namespace

std::optional<Method> parseMethod(std::string_view s) {
    return enumValue(kMethods, s);
}

std::optional<Mode> parseMode(std::string_view s) {
    return enumValue(kModes, s);
}

std::string_view methodName(Method m) {
    return enumName(kMethods, m);
}

std::string_view modeName(Mode m) {
    return enumName(kModes, m);
}

}  // namespace voxwall::render
