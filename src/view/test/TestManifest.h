// Test helpers: manifests and walls built in code, so view tests need no store on disk.
#pragma once

#include <functional>

#include "voxwall/store/Manifest.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::test {

/// A manifest of dims with every brick stored (or those for which keep(box) is true).
/// prefixBytes[k] = voxels of the brick at level k (8-bit samples, no compression).
inline store::Manifest makeManifest(Vec3i dims, int depth, int levels,
                                    std::array<double, 3> spacing = {1, 1, 1},
                                    const std::function<bool(const Box3i&)>& keep = {}) {
    store::Manifest m;
    m.dims = dims;
    m.spacing = spacing;
    m.depth = depth;
    m.levels = levels;
    m.brickSize = store::brickSizeFor(dims, depth, levels);
    const int64_t g = m.gridSize();
    for (int64_t z = 0; z < g; ++z)
        for (int64_t y = 0; y < g; ++y)
            for (int64_t x = 0; x < g; ++x) {
                store::BrickRecord b;
                b.index = {x, y, z};
                b.box = m.brickBox(b.index);
                if (b.box.empty() || (keep && !keep(b.box))) continue;
                b.path = store::octantPath(b.index, depth);
                b.maxValue = 255;
                for (int k = 0; k <= levels; ++k)
                    b.prefixBytes.push_back(uint64_t(toLevel(b.box, k).volume()));
                m.bricks.push_back(b);
            }
    std::sort(m.bricks.begin(), m.bricks.end(), [](auto& a, auto& b) { return a.path < b.path; });
    return m;
}

/// columns x rows tiles of tileM x tileM metres and px x px pixels, square bezels, one node each.
inline wall::Wall makeWall(int columns, int rows, double tileM = 1.0, int px = 100,
                           double bezel = 0) {
    nlohmann::json j = {
        {"layout", {{"columns", columns}, {"rows", rows}}},
        {"resolution", {{"width", px}, {"height", px}}},
        {"dimensions",
         {{"tile_width", tileM},
          {"tile_height", tileM},
          {"tile_borders",
           {{"left", bezel}, {"right", bezel}, {"top", bezel}, {"bottom", bezel}}}}},
        {"tiles_per_node", 1}};
    return wall::Wall::fromJson(j, "test-wall");
}

}  // namespace voxwall::test
