// Job.cpp — a node's configuration from the request, and the single-process render.
#include "voxwall/node/Job.h"

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/node/LocalTransport.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/node/RenderLoop.h"
#include "voxwall/node/TileAssignment.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::node {

NodeConfig nodeConfig(const RenderRequest& request, std::vector<size_t> tiles) {
    NodeConfig c = request.node;
    c.tiles = std::move(tiles);
    return c;
}

void checkAllTiles(const RenderRequest& request) {
    if (!request.outputs.tiles.empty())
        throw ValueError(
            "`tiles` is not supported with a camera path or under mpirun (every tile is drawn)");
}

std::vector<size_t> pickedTiles(const wall::Wall& wall,
                                const std::vector<std::pair<int, int>>& picks) {
    if (picks.empty()) return assignAllTiles(wall).tiles[0];
    std::vector<size_t> out;
    for (size_t i = 0; i < wall.tiles.size(); ++i)
        for (const auto& [c, r] : picks)
            if (wall.tiles[i].col == c && wall.tiles[i].row == r) out.push_back(i);
    for (const auto& [c, r] : picks)
        if (!wall.findTile(c, r))
            throw ValueError(fmt::format("tile ({},{}) is not a tile of the {} wall ({} x {})", c,
                                         r, wall.name, wall.columns, wall.rows));
    return out;
}

int runLocalRender(const RenderRequest& request) {
    const auto& job = request.job;
    const auto& out = request.outputs;
    if (!out.cameraPath.empty()) checkAllTiles(request);
    store::VolumeStore store(job.storeDir);
    NodeRenderer node(store, job, nodeConfig(request, pickedTiles(job.wall, out.tiles)));
    LocalTransport transport(node, [&](const std::vector<TileFrame>& tiles) {
        if (out.writeTiles)
            for (const auto& t : tiles)
                render::writePng(out.outDir / fmt::format("tile_{}_{}.png", t.col, t.row), t.image);
    });
    NodesInfo info;
    info.fallbackLevel = node.fallbackLevel();
    info.gl = node.glDescription();
    info.renderer = render::rendererName(node.renderer());
    RenderLoop loop(request, store.manifest(), transport, info);
    loop.run();
    return 0;
}

}  // namespace voxwall::node
