// Presets: the built-in walls. Kept identical to walls/<name>.json (a test checks it).
#include <map>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::wall {

namespace {

const std::map<std::string, const char*>& presetTexts() {
    static const std::map<std::string, const char*> texts = {
        {"desktop", R"json({
  "format": "voxwall-wall",
  "name": "desktop",
  "description": "One 24-inch 1920x1080 monitor on this machine",
  "layout": { "columns": 1, "rows": 1 },
  "resolution": { "width": 1920, "height": 1080 },
  "dimensions": {
    "tile_width": 0.5313,
    "tile_height": 0.2989,
    "tile_borders": { "left": 0.0, "right": 0.0, "top": 0.0, "bottom": 0.0 },
    "viewing_distance": 0.6
  },
  "nodes": [ { "host": "localhost", "tiles": [ { "column": 0, "row": 0, "display": 0 } ] } ]
}
)json"},
        {"hiperwall", R"json({
  "format": "voxwall-wall",
  "name": "hiperwall",
  "description": "HIPerWall (UC Irvine), the paper's wall: 10x5 Apple 30-inch Cinema HD displays (2560x1600, 0.2505 mm pixels) driven by 25 nodes, 2 tiles each",
  "layout": { "columns": 10, "rows": 5 },
  "resolution": { "width": 2560, "height": 1600 },
  "dimensions": {
    "tile_width": 0.64128,
    "tile_height": 0.4008,
    "tile_borders": { "left": 0.0248, "right": 0.0248, "top": 0.0248, "bottom": 0.0248 },
    "viewing_distance": 3.0
  },
  "tiles_per_node": 2
}
)json"},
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
