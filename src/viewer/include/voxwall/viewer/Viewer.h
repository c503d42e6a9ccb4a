// voxwall/viewer/Viewer.h — `voxwall view`: the interactive front-end (paper section 5.2, with
// the caching and prefetch of its future work), on one machine or on a cluster.
//
// Its window shows the whole wall scaled down, bezels drawn, composed from the tiles the render
// node(s) drew this frame, with a heads-up display; input (Interaction) moves the view. Each
// frame it sends the nodes a node::FrameState through a FrameTransport: the view, whether it
// is moving (then every tile draws the resident fallback texture, made coarser at start-up
// until a whole-wall frame meets --min-fps), the refinement clock's target level
// (node::RefinementClock: one level finer each --refine-ms once every node has it loaded, so
// all tiles switch in the same frame), and the transfer function, method and mode when a key
// changed them. The nodes plan their tiles when the view comes to rest, load them level by level
// through a BrickCache, and prefetch the hull around each tile while idle (node::TileLoader).
//
// On one machine the node is a NodeRenderer in this process that draws every tile at the
// window's scale (LocalTransport); under mpirun the nodes are ranks 1..N-1, each drawing its
// tiles into its own windows and swapping after the swap barrier (docs/CLUSTER.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/Job.h"
#include "voxwall/remote/RemoteServer.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/BrickCache.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::viewer {

/// What the viewer adds to the job (node::RenderRequest): its window, input and logs. What the
/// nodes draw (wall, view, TF, method, mode, channels, the fallback budget it starts from, the
/// refinement step, cache, prefetch, renderer) is the request's.
struct ViewerOptions {
    double minFps = 20;      ///< fallback frames of the whole wall at least this fast
    double settleMs = 150;   ///< after a wheel notch: still for this long = released
    int windowWidth = 1280;  ///< wall area width in pixels (never above the wall's)
    /// Cluster, --windowed: the nodes' tile windows fill the screen's top-left at this scale,
    /// so the control window opens to their right.
    bool besideTileWindows = false;
    bool hud = true, levelOverlay = false;
    int frames = 0;  ///< exit after this many frames (0: until closed)
    std::filesystem::path script, screenshot, log;
    /// --remote: the web remote. The loop applies its changes each frame (as the window's
    /// mouse and keys) and publishes the wall's picture and state to it, at most 10 times a
    /// second while they change.
    remote::RemoteServer* remote = nullptr;
};

struct ViewerSummary {
    int frames = 0, renderedFrames = 0, fallbackFrames = 0;
    int refinements = 0, refineSteps = 0;
    int fallbackLevel = 0;
    double maxFallbackMs = 0, meanFallbackMs = 0;
    store::ReadStats refineStats, prefetchStats;
    store::CacheStats cache;
    std::string renderer;  ///< "cpu" or "gl" (the nodes')
    std::string gl;
};

class Viewer {
  public:
    /// On one machine: a NodeRenderer here draws every tile of request (made by
    /// viewerRequest(..., cluster = false)) with a BrickCache of request.node.cacheBytes.
    /// Opens the window: RuntimeError without a display.
    Viewer(store::VolumeStore& store, const node::RenderRequest& request, ViewerOptions options);
    /// The cluster's front-end (rank 0): the nodes behind transport draw request (made by
    /// viewerRequest(..., cluster = true)): tiles at request.job.scale, sent scaled to a
    /// WallMosaic of request.outputs.mosaicWidth.
    Viewer(node::FrameTransport& transport, const node::NodesInfo& info,
           const store::Manifest& manifest, const node::RenderRequest& request,
           ViewerOptions options);
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    /// Runs until the window closes, a quit key or script event, or options.frames frames;
    /// then ends the nodes (transport finish).
    ViewerSummary run();

  private:
    struct Local;
    struct Impl;
    std::unique_ptr<Local> mLocal;  ///< the one-machine node and transport (else null)
    std::unique_ptr<Impl> mImpl;
};

/// Window pixels per wall pixel: the wall's canvas shrunk to options.windowWidth.
double controlWindowFactor(const wall::Wall& wall, const ViewerOptions& options);

/// The request as the viewer's nodes draw it: on one machine (or a cluster's tile windows
/// beside the control window, options.besideTileWindows) the tiles at the control window's
/// scale, on a cluster's fullscreen windows at the monitors' own resolution; sent scaled to the
/// control window's mosaic; on a cluster with the nodes' tile windows; no tile files.
node::RenderRequest viewerRequest(node::RenderRequest request, const ViewerOptions& options,
                                  bool cluster);

}  // namespace voxwall::viewer
