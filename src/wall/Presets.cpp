// Presets: the built-in walls, walls/<name>.json embedded at build time (cmake/EmbedWalls.cmake).
#include <map>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::wall {

namespace {

/// name -> the text of walls/<name>.json (embedded at build time, src/wall/CMakeLists.txt).
const std::map<std::string, const char*>& presetTexts() {
    static const std::map<std::string, const char*> texts = {
#include "WallPresets.inc"
    };
    return texts;
}

}  // namespace

Wall Wall::preset(const std::string& name) {
    const auto& texts = presetTexts();
    const auto it = texts.find(name);
    if (it == texts.end())
        throw ValueError(
            fmt::format("no wall preset '{}' (presets: {})", name, fmt::join(presetNames(), ", ")));
    return fromJson(parseJson(it->second, "preset:" + name), "preset:" + name);
}

std::vector<std::string> Wall::presetNames() {
    std::vector<std::string> names;
    for (const auto& [name, text] : presetTexts()) names.push_back(name);
    return names;
}

}  // namespace voxwall::wall
