// ClusterWorker.cpp — the render node's frame loop, and the test hook for faults.
#include "ClusterWorker.h"

#include <csignal>
#include <cstdlib>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "FrameChannel.h"
#include "TilePackets.h"
#include "voxwall/render/Image.h"

namespace voxwall::cluster {

namespace {

/// $VOXWALL_DEBUG_FAULT = "kill:RANK:FRAME" or "hang:RANK:FRAME": that rank dies (SIGKILL) or
/// stops answering before drawing that frame. For the fault tests only.
void injectFault(int rank, int64_t frame) {
    const char* env = std::getenv("VOXWALL_DEBUG_FAULT");
    if (!env) return;
    char kind[16] = {};
    int r = -1;
    long long f = -1;
    if (std::sscanf(env, "%15[a-z]:%d:%lld", kind, &r, &f) != 3 || r != rank || f != frame) return;
    if (std::string(kind) == "kill") std::raise(SIGKILL);
    if (std::string(kind) == "hang")
        for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

}  // namespace

ClusterWorker::ClusterWorker(MpiSession& mpi, NodeRenderer& node, const RenderRequest& request,
                             NodeWindows* windows)
    : mMpi(mpi), mNode(node), mRequest(request), mWindows(windows) {}

int ClusterWorker::run() {
    FrameChannel channel(mMpi);
    const auto& job = mRequest.job;
    std::vector<TileFrame> last;
    for (;;) {
        const FrameState state = channel.broadcast(nullptr, std::nullopt);
        if (state.quit) break;
        injectFault(mMpi.rank(), state.frame);
        std::vector<TileFrame> tiles = mNode.renderFrame(state);
        if (mWindows) mWindows->draw(tiles);
        FrameChannel::Report mine{mNode.readyFor(state.targetLevel - 1), mNode.finestLevel()};
        channel.reportAndSwap(state.frame, mine, std::nullopt);
        if (mWindows) mWindows->swap();  // every monitor of the wall changes now
        // Present: headless, that is handing the front-end this frame's tiles, downscaled to
        // their size in the mosaic (a 2560x1600 tile would be 16 MiB of RGBA).
        std::vector<TilePacket> packets;
        for (const auto& t : tiles) {
            TilePacket p;
            p.width = t.image.width;
            p.height = t.image.height;
            p.frame = t;
            const auto [w, h] = mosaicTileSize(job.wall, job.options.scale,
                                               mRequest.cluster.mosaicWidth, t.col, t.row);
            if (w != t.image.width || h != t.image.height) p.frame.image = t.image.resized(w, h);
            packets.push_back(std::move(p));
        }
        mMpi.send(packTiles(packets, mNode.stats()), 0, kTagTiles);
        last = std::move(tiles);
    }
    if (job.writeTiles)
        for (const auto& t : last)
            render::writePng(job.outDir / fmt::format("tile_{}_{}.png", t.col, t.row), t.image);
    channel.finalBarrier(std::nullopt);
    return 0;
}

}  // namespace voxwall::cluster
