// voxwall/node/LocalTransport.h — the FrameTransport of one process that is front-end and
// render node at once: frames go straight to one NodeRenderer that draws every tile (`voxwall
// render --camera-path` without mpirun, and `voxwall view` on one machine).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/NodeRenderer.h"

namespace voxwall::node {

class LocalTransport final : public FrameTransport {
  public:
    /// onFinish: gets the last frame's tiles when the front-end finishes (e.g. to write them).
    explicit LocalTransport(NodeRenderer& node,
                            std::function<void(const std::vector<TileFrame>&)> onFinish = {})
        : mNode(node), mOnFinish(std::move(onFinish)) {}

    NodeReport runFrame(const FrameState& state) override {
        mTiles = mNode.renderFrame(state);
        return {mNode.readyFor(state.targetLevel - 1), mNode.finestLevel()};
    }
    FrameTiles collectTiles() override {
        FrameTiles out;
        out.nodes = mNode.stats();
        for (const auto& t : mTiles) {
            TilePacket p;
            p.width = t.image.width;
            p.height = t.image.height;
            p.host = "localhost";
            p.frame = t;
            out.tiles.push_back(std::move(p));
        }
        return out;
    }
    void finish() override {
        if (mOnFinish) mOnFinish(mTiles);
    }
    int ranks() const override { return 1; }

  private:
    NodeRenderer& mNode;
    std::function<void(const std::vector<TileFrame>&)> mOnFinish;
    std::vector<TileFrame> mTiles;
};

}  // namespace voxwall::node
