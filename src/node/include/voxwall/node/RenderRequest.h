// voxwall/node/RenderRequest.h — what a `render` or `view` job asks of the node engine, and what
// a front-end learns about the nodes. MPI-free: the same request runs in one process (over a
// LocalTransport, runLocalRender) and under mpirun (node::runDistributedRender).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/render/RenderJob.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::node {

/// The render nodes' windows (`voxwall view` on a cluster; `render` opens none).
struct WindowOptions {
    bool enabled = false;   ///< one window per tile on each node
    bool windowed = false;  ///< --windowed: windows at the tiles' wall positions, scaled;
                            ///< else fullscreen on the monitor each tile's `display` names
    double scale = 1.0;     ///< windowed: window pixels per tile pixel
};

struct ClusterOptions {
    double refineMs = 250;             ///< --refine-ms: time between refinement steps
    std::filesystem::path cameraPath;  ///< --camera-path (empty: one still frame)
    int mosaicWidth = 4096;            ///< wall.png / frame mosaics at most this wide
    WindowOptions windows;
    uint64_t cacheBytes = 0;  ///< each node's BrickCache (0: none)
    bool prefetch = false;    ///< each node prefetches its tiles' hulls while idle
};

struct RenderRequest {
    render::RenderJob job;
    ClusterOptions cluster;
};

/// What the front-end learns about the nodes at start-up.
struct ClusterInfo {
    int ranks = 1;
    int fallbackLevel = 0;      ///< the nodes' fallback texture level (the coarsest of them)
    std::string gl;             ///< what the nodes render with (a node's description)
    std::string renderer;       ///< "cpu" or "gl" (or a count of each where nodes differ)
    nlohmann::json assignment;  ///< tiles per rank and host
};

/// An interactive front-end: runs its own frame loop over the transport, and must end with
/// transport.finish(). manifest: the store's, as rank 0 opened it. Returns the exit code.
using FrontEnd = std::function<int(FrameTransport& transport, const ClusterInfo& info,
                                   const store::Manifest& manifest)>;

/// The NodeRenderer setup of a node that draws `tiles` (indices into request.job.wall.tiles).
NodeSetup nodeSetup(const RenderRequest& request, std::vector<size_t> tiles);

/// ValueError if the request picks tiles (--tiles): a camera path and an MPI job draw them all.
void checkAllTiles(const RenderRequest& request);

/// The request in this process, without MPI: one NodeRenderer draws every tile over a
/// LocalTransport, and ClusterMaster runs the frames, writes the outputs and prints the summary.
/// Returns the exit code.
int runLocalRender(const RenderRequest& request);

}  // namespace voxwall::node
