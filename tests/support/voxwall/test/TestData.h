// voxwall/test/TestData.h — small stores, walls and image comparisons for the tests (test
// support, header-only; used by the render and cluster tests).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "voxwall/io/Phantom.h"
#include "voxwall/render/Image.h"
#include "voxwall/store/Converter.h"
#include "voxwall/test/TempDir.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::test {

/// Converts reader into the store `path` (quiet, two threads).
inline std::filesystem::path convertForTest(io::VolumeReader& reader,
                                            const std::filesystem::path& path, int levels,
                                            int depth) {
    store::ConvertOptions opt;
    opt.levels = levels;
    opt.depth = depth;
    opt.quiet = true;
    opt.threads = 2;
    store::convertVolume(reader, path, opt);
    return path;
}

/// A store of the synthetic benchmark volume (nested textured shells) in dir/name.
inline std::filesystem::path syntheticStore(const TempDir& dir, Vec3i dims, int levels,
                                            int depth = 2,
                                            const std::string& name = "synthetic.store") {
    auto reader = io::synthetic(dims);
    return convertForTest(*reader, dir.path / name, levels, depth);
}

/// cols x rows tiles of w x h pixels, 1 mm pixels, no bezels. perNode 0: every tile on one node
/// "localhost"; else perNode tiles per node, hosts node00, node01, ...
inline wall::Wall gridWall(int cols, int rows, int w, int h, int perNode = 0) {
    wall::Wall wall;
    wall.name = "test";
    wall.columns = cols;
    wall.rows = rows;
    wall.tileWidthPx = w;
    wall.tileHeightPx = h;
    wall.tileWidthM = w * 1e-3;
    wall.tileHeightM = h * 1e-3;
    const int tiles = cols * rows;
    const int per = perNode > 0 ? perNode : tiles, nodes = (tiles + per - 1) / per;
    for (int n = 0; n < nodes; ++n)
        wall.nodes.push_back({perNode > 0 ? fmt::format("node{:02}", n) : "localhost"});
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const int i = r * cols + c, n = i / per;
            wall.tiles.push_back({c, r, n, wall.nodes[size_t(n)].host, i % per, std::nullopt});
        }
    wall.validate("test wall");
    return wall;
}

/// Largest per-channel difference of two images of the same size.
inline int maxDiff(const render::Image& a, const render::Image& b) {
    int m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        m = std::max(m, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
    return m;
}

}  // namespace voxwall::test
