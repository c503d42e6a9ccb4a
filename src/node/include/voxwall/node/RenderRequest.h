// voxwall/node/RenderRequest.h — what a `render` or `view` job asks of the node engine, and what
// a front-end learns about the nodes. MPI-free: the same request runs in one process (over a
// LocalTransport, runLocalRender) and under mpirun (cluster::runDistributedRender).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::node {

/// A whole `voxwall render` (or what a `view` shares with it): the store, the wall and view, the
/// plan, the TF, how tiles are drawn, and where the outputs go.
struct RenderJob {
    std::filesystem::path storeDir;
    wall::Wall wall;
    view::ViewParams view;
    view::PlanOptions plan;
    render::TransferFunction tf;
    RenderOptions options;
    std::filesystem::path outDir;
    render::GlPlatform platform = render::GlPlatform::Auto;
    render::Renderer renderer =
        render::Renderer::Auto;  ///< per node (auto: GL on a hardware device)
    bool writeTiles = true;      ///< tile_<col>_<row>.png (the mosaics are always written)
    ChannelView channels;        ///< --channels, --blend (multichannel stores)
    std::vector<ChannelWindow> channelWindows;  ///< --channel-window
};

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
    RenderJob job;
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

/// The NodeRenderer setup of a node that draws `tiles` (indices into request.job.wall.tiles).
NodeSetup nodeSetup(const RenderRequest& request, std::vector<size_t> tiles);

/// The indices into wall.tiles of the (col, row) tiles picked (all of them if none is);
/// ValueError naming a pick that is not a tile of the wall.
std::vector<size_t> pickedTiles(const wall::Wall& wall,
                                const std::vector<std::pair<int, int>>& picks);

/// ValueError if the request picks tiles (--tiles): a camera path and an MPI job draw them all.
void checkAllTiles(const RenderRequest& request);

/// The request in this process, without MPI: one NodeRenderer draws every tile (or the picked
/// ones of a plain render) over a LocalTransport, and ClusterMaster runs the frames (one still
/// frame that waits for its loads, or the camera path), writes the outputs and prints the
/// summary. Returns the exit code.
int runLocalRender(const RenderRequest& request);

}  // namespace voxwall::node
