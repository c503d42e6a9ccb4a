// voxwall/viewer/Viewer.h — the interactive viewer on one machine: one window showing the whole
// wall scaled down, bezels drawn (paper section 5.2, with the caching and prefetch of its
// future work).
//
// While the view moves every tile draws the resident fallback texture, whose level is made
// coarser at start-up until a whole-wall frame meets --min-fps. When the interaction ends the
// wall is planned (frustum clipping, level per tile), a TileLoader reads the tiles level by
// level on a worker thread, and a RefinementClock switches all tiles to the next level in the
// same frame. The wall is composed on the CPU (WallMosaic) from per-tile renders at the
// window's scale and shown through the render module's ImagePresenter, so the viewer itself
// issues no GL calls.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "voxwall/render/RenderParams.h"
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
    std::string tf = "gray";                      ///< preset name or TF file
    uint64_t fallbackBudget = uint64_t{1} << 24;  ///< voxels; then coarser until minFps holds
    double minFps = 10;     ///< fallback frames of the whole wall at least this fast
    double refineMs = 250;  ///< time between refinement steps
    double settleMs = 150;  ///< after a wheel notch: still for this long = released
    uint64_t cacheBytes = uint64_t{256} << 20;  ///< BrickCache limit; 0: no cache
    bool prefetch = true;
    int windowWidth = 1280;  ///< wall area width in pixels (never above the wall's)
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
    std::string gl;
};

class Viewer {
  public:
    /// Sets the store's cache (options.cacheBytes). Opens the window: RuntimeError without a
    /// display.
    Viewer(store::VolumeStore& store, ViewerOptions options);
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    /// Runs until the window closes, a quit key or script event, or options.frames frames.
    ViewerSummary run();

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::viewer
