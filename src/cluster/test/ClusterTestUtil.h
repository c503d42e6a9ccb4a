// ClusterTestUtil.h — small stores and walls for the cluster tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "voxwall/io/Phantom.h"
#include "voxwall/store/Converter.h"
#include "voxwall/test/TempDir.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::test {



inline std::filesystem::path syntheticStore(const TempDir& dir, Vec3i dims, int levels = 3,
                                            int depth = 2, const std::string& name = "s.store") {
    auto reader = io::synthetic(dims);
    store::ConvertOptions opt;
    opt.levels = levels;
    opt.depth = depth;
    opt.quiet = true;
    opt.threads = 2;
    const auto path = dir.path / name;
    store::convertVolume(*reader, path, opt);
    return path;
}

/// cols x rows tiles of w x h px, `perNode` tiles per node (hosts node00, node01, ...).
inline wall::Wall gridWall(int cols, int rows, int w, int h, int perNode = 2) {
    wall::Wall wall;
    wall.name = "test";
    wall.columns = cols;
    wall.rows = rows;
    wall.tileWidthPx = w;
    wall.tileHeightPx = h;
    wall.tileWidthM = w * 1e-3;
    wall.tileHeightM = h * 1e-3;
    const int tiles = cols * rows, nodes = (tiles + perNode - 1) / perNode;
    for (int n = 0; n < nodes; ++n) wall.nodes.push_back({fmt::format("node{:02}", n)});
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const int i = r * cols + c, n = i / perNode;
            wall.tiles.push_back({c, r, n, wall.nodes[size_t(n)].host, i % perNode, std::nullopt});
        }
    wall.validate("test wall");
    return wall;
}

}  // namespace voxwall::test
