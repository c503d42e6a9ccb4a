// ClusterWorker.cpp — the render node's frame loop.
#include "ClusterWorker.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "FrameChannel.h"
#include "TilePackets.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/render/Image.h"

namespace voxwall::cluster {

ClusterWorker::ClusterWorker(MpiSession& mpi, NodeRenderer& node, const RenderRequest& request,
                             NodeWindows* windows)
    : mMpi(mpi), mNode(node), mRequest(request), mWindows(windows) {}

namespace {

/// The tile's picture at w x h (its full size, or downscaled for the mosaic): read back from the
/// backend's picture when the node kept it there, only that many pixels.
render::Image tileImage(const TileFrame& t, std::array<float, 3> background, int w, int h,
                        double* readMs) {
    const Stopwatch reading;
    render::Image out;
    if (t.picture)
        out = t.picture->image(background, w, h);
    else
        out = w == t.image.width && h == t.image.height ? t.image : t.image.resized(w, h);
    if (readMs) *readMs = reading.ms();
    return out;
}

}  // namespace

int ClusterWorker::run() {
    FrameChannel channel(mMpi);
    const auto& job = mRequest.job;
    const auto& out = mRequest.outputs;
    const auto background = job.params.background;
    std::vector<TileFrame> last;
    for (;;) {
        const FrameState state = channel.broadcast(nullptr);
        if (state.quit) break;
        mMpi.faultPoint(state.frame);  // the fault tests' hook
        std::vector<TileFrame> tiles = mNode.renderFrame(state);
        if (mWindows) mWindows->draw(tiles, background);  // in-GPU where the contexts share
        FrameChannel::Report mine{mNode.readyFor(state.targetLevel - 1), mNode.finestLevel()};
        channel.reportAndSwap(state.frame, mine);
        if (mWindows) mWindows->swap();  // every monitor of the wall changes now
        // Present: headless, that is handing the front-end this frame's tiles, downscaled to
        // their size in the mosaic (a 2560x1600 tile would be 16 MiB of RGBA): only the
        // downscaled pixels are read back.
        std::vector<TilePacket> packets;
        for (const auto& t : tiles) {
            TilePacket p;
            p.width = t.picture ? t.picture->width() : t.image.width;
            p.height = t.picture ? t.picture->height() : t.image.height;
            p.frame = t;
            p.frame.picture.reset();
            const auto [w, h] =
                mosaicTileSize(job.wall, job.scale, mRequest.outputs.mosaicWidth, t.col, t.row);
            double readMs = 0;
            p.frame.image = tileImage(t, background, w, h, &readMs);
            p.frame.readMs += readMs;
            packets.push_back(std::move(p));
        }
        mMpi.send(packTiles(packets, mNode.stats()), 0, kTagTiles,
                  fmt::format("did not take the tiles of frame {}", state.frame));
        last = std::move(tiles);
    }
    if (out.writeTiles)
        for (const auto& t : last) {
            const int w = t.picture ? t.picture->width() : t.image.width;
            const int h = t.picture ? t.picture->height() : t.image.height;
            render::writePng(out.outDir / fmt::format("tile_{}_{}.png", t.col, t.row),
                             tileImage(t, background, w, h, nullptr));
        }
    last.clear();  // the pictures go back to the node's backend before it goes
    channel.finalBarrier();
    return 0;
}

}  // namespace voxwall::cluster
