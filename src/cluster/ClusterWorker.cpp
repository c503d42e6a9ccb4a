// ClusterWorker.cpp — the render node's frame loop.
#include "ClusterWorker.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "FrameChannel.h"
#include "TilePackets.h"
#include "voxwall/render/Image.h"

namespace voxwall::cluster {

ClusterWorker::ClusterWorker(MpiSession& mpi, NodeRenderer& node, const RenderRequest& request,
                             NodeWindows* windows)
    : mMpi(mpi), mNode(node), mRequest(request), mWindows(windows) {}

int ClusterWorker::run() {
    FrameChannel channel(mMpi);
    const auto& job = mRequest.job;
    std::vector<TileFrame> last;
    for (;;) {
        const FrameState state = channel.broadcast(nullptr);
        if (state.quit) break;
        mMpi.faultPoint(state.frame);  // the fault tests' hook
        std::vector<TileFrame> tiles = mNode.renderFrame(state);
        if (mWindows) mWindows->draw(tiles);
        FrameChannel::Report mine{mNode.readyFor(state.targetLevel - 1), mNode.finestLevel()};
        channel.reportAndSwap(state.frame, mine);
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
        mMpi.send(packTiles(packets, mNode.stats()), 0, kTagTiles,
                  fmt::format("did not take the tiles of frame {}", state.frame));
        last = std::move(tiles);
    }
    if (job.writeTiles)
        for (const auto& t : last)
            render::writePng(job.outDir / fmt::format("tile_{}_{}.png", t.col, t.row), t.image);
    channel.finalBarrier();
    return 0;
}

}  // namespace voxwall::cluster
