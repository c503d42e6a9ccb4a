// RenderRequest.cpp — a node's setup from the request, and the single-process render.
#include "voxwall/node/RenderRequest.h"

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/node/ClusterMaster.h"
#include "voxwall/node/LocalTransport.h"
#include "voxwall/node/TileAssignment.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::node {

NodeSetup nodeSetup(const RenderRequest& request, std::vector<size_t> tiles) {
    const auto& job = request.job;
    NodeSetup s;
    s.cacheBytes = request.cluster.cacheBytes;
    s.prefetch = request.cluster.prefetch;
    s.wall = job.wall;
    s.plan = job.plan;
    s.options = job.options;
    s.tf = job.tf;
    s.tiles = std::move(tiles);
    s.renderer = job.renderer;
    s.channels = job.channels;
    s.channelWindows = job.channelWindows;
    return s;
}

void checkAllTiles(const RenderRequest& request) {
    const auto& job = request.job;
    if (!job.options.tiles.empty())
        throw ValueError(
            "--tiles is not supported with a camera path or under mpirun (every tile is drawn)");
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
    if (!request.cluster.cameraPath.empty()) checkAllTiles(request);
    store::VolumeStore store(job.storeDir);
    NodeRenderer node(store, nodeSetup(request, pickedTiles(job.wall, job.options.tiles)),
                      job.platform);
    LocalTransport transport(node, [&](const std::vector<TileFrame>& tiles) {
        if (job.writeTiles)
            for (const auto& t : tiles)
                render::writePng(job.outDir / fmt::format("tile_{}_{}.png", t.col, t.row), t.image);
    });
    ClusterInfo info;
    info.fallbackLevel = node.fallbackLevel();
    info.gl = node.glDescription();
    info.renderer = render::rendererName(node.renderer());
    ClusterMaster master(request, store.manifest(), transport, info);
    master.run();
    return 0;
}

}  // namespace voxwall::node
