// voxwall/node/FrameTransport.h — how a front-end reaches the render nodes: over MPI
// (MpiTransport) or, in a single process, by calling the one NodeRenderer directly
// (LocalTransport). MPI-free, so the front-ends that hold a frame loop and the refinement clock
// (RenderLoop for `render`, viewer::Viewer for `view`) never see MPI.
#pragma once

#include <string>
#include <vector>

#include "voxwall/node/FrameState.h"
#include "voxwall/node/NodeRenderer.h"

namespace voxwall::node {

/// The nodes' combined answer after a frame (a reduction over all nodes).
struct NodeReport {
    bool readyForNext = true;   ///< every node has level target-1 loaded for its tiles
    int finestLevel = INT_MAX;  ///< the finest level any tile of any node uses
};

/// One tile as the front-end receives it.
struct TilePacket {
    int rank = 0;
    std::string host;
    int width = 0, height = 0;  ///< the tile's full rendered size (the image may be downscaled)
    TileFrame frame;
};

/// A frame's tiles from every node, and the nodes' load and cache statistics summed.
struct FrameTiles {
    std::vector<TilePacket> tiles;
    NodeStats nodes;  ///< sums over the nodes; loading/prefetching: any node is
};

/// a += b for the statistics of two nodes.
void addNodeStats(NodeStats& a, const NodeStats& b);

class FrameTransport {
  public:
    virtual ~FrameTransport() = default;
    /// Sends the frame state; every node draws it, reports, and meets the swap barrier.
    virtual NodeReport runFrame(const FrameState& state) = 0;
    /// The frame's tiles, after the barrier (each node presents them).
    virtual FrameTiles collectTiles() = 0;
    /// Ends the nodes' loops; they write their last frame's tile images when writeTiles.
    virtual void finish() = 0;
    virtual int ranks() const = 0;
};

}  // namespace voxwall::node
