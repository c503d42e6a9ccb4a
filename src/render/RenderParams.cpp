// RenderParams.cpp — names of methods and modes.
#include "voxwall/render/RenderParams.h"

namespace voxwall::render {

std::optional<Method> parseMethod(std::string_view s) {
    return enumValue(kMethodNames, s);
}

std::optional<Mode> parseMode(std::string_view s) {
    return enumValue(kModeNames, s);
}

std::string_view methodName(Method m) {
    return enumName(kMethodNames, m);
}

std::string_view modeName(Mode m) {
    return enumName(kModeNames, m);
}

}  // namespace voxwall::render
