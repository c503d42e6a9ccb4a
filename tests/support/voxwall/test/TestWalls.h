// voxwall/test/TestWalls.h — the text of a small wall file for the viewer and cluster tests
// (test support, header-only).
#pragma once

#include <string>
#include <vector>

#include <fmt/format.h>

namespace voxwall::test {

struct TestTile {
    int column = 0, row = 0, display = 0;
};
struct TestNode {
    std::string host;
    std::vector<TestTile> tiles;
};

/// A `columns` x `rows` wall of `width` x `height`-pixel tiles, 1 mm a pixel, with 10 mm bezels
/// on every side when `bezels`; `nodes` say which host drives which tile on which display.
inline std::string testWallJson(const std::string& name, int columns, int rows, int width,
                                int height, const std::vector<TestNode>& nodes,
                                bool bezels = true) {
    std::string list;
    for (const auto& n : nodes) {
        std::string tiles;
        for (const auto& t : n.tiles)
            tiles += fmt::format(R"({}{{"column": {}, "row": {}, "display": {}}})",
                                 tiles.empty() ? "" : ", ", t.column, t.row, t.display);
        list += fmt::format(R"({}{{"host": "{}", "tiles": [{}]}})", list.empty() ? "" : ",\n  ",
                            n.host, tiles);
    }
    return fmt::format(R"({{
  "format": "voxwall-wall", "name": "{}",
  "layout": {{"columns": {}, "rows": {}}}, "resolution": {{"width": {}, "height": {}}},
  "dimensions": {{"tile_width": {}, "tile_height": {}{}}},
  "nodes": [{}]
}})",
                       name, columns, rows, width, height, width / 1000.0, height / 1000.0,
                       bezels ? R"(,
                 "tile_borders": {"left": 0.01, "right": 0.01, "top": 0.01, "bottom": 0.01})"
                              : "",
                       list);
}

}  // namespace voxwall::test
