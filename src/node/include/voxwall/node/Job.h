// voxwall/node/Job.h — the job description: what a `render`, `view` or `demo` asks of the node
// engine, in one request from the command line to every node. MPI-free: the same request runs
// in one process (over a LocalTransport, runLocalRender) and under mpirun
// (cluster::runDistributedRender, cluster::startCluster), where every rank parses the same
// command line into it.
//
//   RenderRequest
//   ├─ Job          what every node draws: store, wall, view, plan, TF, render parameters,
//   │               channels, scale, budgets (the same on all nodes for the whole job; frames
//   │               change the view, and FrameState may change TF, method, mode, channels)
//   ├─ NodeConfig   what differs per node: its tiles, renderer, GL platform, cache, prefetch,
//   │               windows, read-back (the request holds the defaults; nodeConfig() gives
//   │               each node its own with its tiles)
//   └─ Outputs      what is made of the pictures: the tiles picked, the camera path, the
//                   mosaic width, the output folder and whether tile images are written
//
// docs/ARCHITECTURE.md ("The job description", "How to add a render option") follows a flag
// from the command line to the node that uses it.
#pragma once

#include <climits>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/node/FrameState.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::node {

/// What every node of the job draws, and how.
struct Job {
    std::filesystem::path storeDir;
    wall::Wall wall;
    view::ViewParams view;   ///< the first view (a camera path and the viewer's frames move it)
    view::PlanOptions plan;  ///< per-tile budget and level policy
    render::TransferFunction tf;  ///< with its window and opacity
    render::RenderParams params;  ///< method, mode, sampling, iso, background
    /// The channels shown (FrameState::channels changes it) and per-channel windows over the
    /// defaults (node/LevelVolumes.h channelSettings); grey stores ignore both.
    ChannelView channels;
    std::vector<ChannelWindow> channelWindows;
    double scale = 1.0;                           ///< tile pixels: widthPx*scale x heightPx*scale
    bool fallbackOnly = false;                    ///< draw every tile from the fallback volume
    uint64_t fallbackBudget = uint64_t{1} << 24;  ///< voxels of the fallback texture
    uint64_t textureBytes = UINT64_MAX;           ///< per texture (tile and fallback)
    double refineMs = 250;                        ///< the refinement clock's step
    int repeat = 1;  ///< draws per tile of a plain render; renderMs is the fastest (benchmarks)
};

/// The render nodes' windows (`voxwall view` on a cluster; `render` opens none).
struct WindowOptions {
    bool enabled = false;   ///< one window per tile on each node
    bool windowed = false;  ///< --windowed: windows at the tiles' wall positions, scaled;
                            ///< else fullscreen on the monitor each tile's `display` names
    double scale = 1.0;     ///< windowed: window pixels per tile pixel
};

/// What differs from node to node (or is the node's own business).
struct NodeConfig {
    std::vector<size_t> tiles;  ///< indices into job.wall.tiles this node draws
    render::Renderer renderer = render::Renderer::Auto;  ///< auto: GL on a hardware device
    render::GlPlatform platform = render::GlPlatform::Auto;
    uint64_t cacheBytes = 0;   ///< BrickCache of decoded bricks on this node (0: none)
    bool prefetch = false;     ///< prefetch each tile's hull into the cache while idle
    unsigned loadThreads = 0;  ///< store reader threads (0: all cores)
    /// Tile windows of its own: a GL context shares objects with them (windows.enabled).
    WindowOptions windows;
    bool readBack = true;  ///< false: TileFrame::picture, not ::image (read what is needed)
};

/// What is made of the nodes' pictures (the render loop's frames and files; the nodes send
/// their tiles downscaled to mosaicWidth and, under mpirun, write their own tile images).
struct Outputs {
    std::vector<std::pair<int, int>> tiles;  ///< --tiles: (col, row) picked; empty: all
    std::filesystem::path cameraPath;        ///< --camera-path (empty: one still frame)
    int mosaicWidth = 4096;                  ///< wall.png / frame mosaics at most this wide
    std::filesystem::path outDir;            ///< render's outputs
    bool writeTiles = true;  ///< tile_<col>_<row>.png (the mosaics are always written)
};

/// The one request type of `render`, `view` and `demo`.
struct RenderRequest {
    Job job;
    NodeConfig node;  ///< every node's defaults; its tiles come from the assignment
    Outputs outputs;
};

/// What the front-end learns about the nodes at start-up (one process or an MPI job alike).
struct NodesInfo {
    int ranks = 1;
    int fallbackLevel = 0;      ///< the nodes' fallback texture level (the coarsest of them)
    std::string gl;             ///< what the nodes render with (a node's description)
    std::string renderer;       ///< "cpu" or "gl" (or a count of each where nodes differ)
    nlohmann::json assignment;  ///< tiles per rank and host
};

/// The configuration of a node that draws `tiles` (indices into request.job.wall.tiles).
NodeConfig nodeConfig(const RenderRequest& request, std::vector<size_t> tiles);

/// The indices into wall.tiles of the (col, row) tiles picked (all of them if none is);
/// ValueError naming a pick that is not a tile of the wall.
std::vector<size_t> pickedTiles(const wall::Wall& wall,
                                const std::vector<std::pair<int, int>>& picks);

/// ValueError if the request picks tiles (--tiles): a camera path and an MPI job draw them all.
void checkAllTiles(const RenderRequest& request);

/// The request in this process, without MPI: one NodeRenderer draws every tile (or the picked
/// ones of a plain render) over a LocalTransport, and RenderLoop runs the frames (one still
/// frame that waits for its loads, or the camera path), writes the outputs and prints the
/// summary. Returns the exit code.
int runLocalRender(const RenderRequest& request);

}  // namespace voxwall::node
