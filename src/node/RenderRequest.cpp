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
    return s;
}

void checkAllTiles(const RenderRequest& request) {
    const auto& job = request.job;
    if (!job.options.tiles.empty())
        throw ValueError(
            "--tiles is not supported with a camera path or under mpirun (every tile is drawn)");
}

int runLocalRender(const RenderRequest& request) {
    checkAllTiles(request);
    const auto& job = request.job;
    store::VolumeStore store(job.storeDir);
    NodeRenderer node(store, nodeSetup(request, assignAllTiles(job.wall).tiles[0]), job.platform);
    LocalTransport transport(node, [&](const std::vector<TileFrame>& tiles) {
        if (job.writeTiles)
            for (const auto& t : tiles)
                render::writePng(job.outDir / fmt::format("tile_{}_{}.png", t.col, t.row), t.image);
    });
    ClusterMaster master(request, store.manifest(), transport, node.fallbackLevel(),
                         node.glDescription(), std::string(render::rendererName(node.renderer())));
    return master.run();
}

}  // namespace voxwall::node
