// MpiTransport.cpp — the front-end's side of each frame.
#include "MpiTransport.h"

#include <fmt/format.h>

#include "TilePackets.h"

namespace voxwall::cluster {

NodeReport MpiTransport::runFrame(const FrameState& state) {
    mFrame = state.frame;
    mMpi.faultPoint(state.frame);
    mChannel.broadcast(&state);
    // The front-end draws nothing: it is ready for any level and uses none.
    const auto r = mChannel.reportAndSwap(state.frame, {true, INT_MAX});
    return {r.ready, r.finest};
}

FrameTiles MpiTransport::collectTiles() {
    FrameTiles all;
    for (int r = 1; r < mMpi.size(); ++r) {
        const std::string bytes =
            mMpi.receive(r, kTagTiles, fmt::format("did not send its tiles of frame {}", mFrame));
        FrameTiles node = unpackTiles(bytes, r, mMpi.hostOf(r));
        for (auto& t : node.tiles) all.tiles.push_back(std::move(t));
        addNodeStats(all.nodes, node.nodes);
    }
    return all;
}

void MpiTransport::finish() {
    FrameState quit;
    quit.quit = true;
    quit.frame = mFrame + 1;
    mChannel.broadcast(&quit);
    mChannel.finalBarrier();
}

}  // namespace voxwall::cluster
