// NodeNames.h — private to the cluster module: the node engine's types it passes around, by their
// short names (the MPI code wraps the node module; it does not redefine any of them).
#pragma once

#include "voxwall/node/FrameState.h"
#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/Job.h"
#include "voxwall/node/NodeRenderer.h"

namespace voxwall::cluster {

using node::addNodeStats;
using node::FrameState;
using node::FrameTiles;
using node::FrameTransport;
using node::mosaicTileSize;
using node::NodeRenderer;
using node::NodeReport;
using node::NodeStats;
using node::RenderRequest;
using node::TileFrame;
using node::TilePacket;
using node::WindowOptions;

}  // namespace voxwall::cluster
