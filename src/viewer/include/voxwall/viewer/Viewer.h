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
#include "voxwall/node/RenderRequest.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/BrickCache.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::viewer {

struct ViewerOptions {
    wall::Wall wall;
    view::ViewParams view;
    view::PlanOptions plan;
    render::RenderParams params;
    std::string tf = "gray";  ///< preset name or TF file
    /// The channels shown at the start (keys 1-9, C, B change them) and per-channel windows.
    node::ChannelView channels;
    std::vector<node::ChannelWindow> channelWindows;
    uint64_t fallbackBudget = uint64_t{1} << 24;  ///< voxels; then coarser until minFps holds
    double minFps = 20;     ///< fallback frames of the whole wall at least this fast
    double refineMs = 250;  ///< time between refinement steps
    double settleMs = 150;  ///< after a wheel notch: still for this long = released
    uint64_t cacheBytes = uint64_t{256} << 20;  ///< BrickCache limit; 0: no cache
    bool prefetch = true;
    int windowWidth = 1280;  ///< wall area width in pixels (never above the wall's)
    render::GlPlatform platform = render::GlPlatform::Auto;  ///< the local node's context
    render::Renderer renderer = render::Renderer::Auto;      ///< what draws the local tiles
    /// Cluster, --windowed: the nodes' tile windows fill the screen's top-left at this scale,
    /// so the control window opens to their right.
    bool besideTileWindows = false;
    bool hud = true, levelOverlay = false;
    int frames = 0;  ///< exit after this many frames (0: until closed)
    std::filesystem::path script, screenshot, log;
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
    /// On one machine: a NodeRenderer here draws every tile; sets the store's cache
    /// (options.cacheBytes). Opens the window: RuntimeError without a display.
    Viewer(store::VolumeStore& store, ViewerOptions options);
    /// The cluster's front-end (rank 0): the nodes behind transport draw the tiles at tileScale
    /// and send them scaled to a WallMosaic of mosaicWidth (node::ClusterOptions).
    Viewer(node::FrameTransport& transport, const node::ClusterInfo& info,
           const store::Manifest& manifest, ViewerOptions options, double tileScale,
           int mosaicWidth);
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

/// Window pixels per wall pixel for these options: the wall's canvas shrunk to windowWidth.
double controlWindowFactor(const ViewerOptions& options);

}  // namespace voxwall::viewer
