// voxwall view STORE [--wall W] [view options] [--cache-mb N] [--refine-ms MS] [--script FILE]
// [--frames N] [--screenshot FILE] [--log FILE] [--windowed] — the interactive viewer, on one
// machine or under mpirun (docs/VIEWER.md).
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "ViewOptions.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/viewer/Viewer.h"

namespace voxwall::app {
namespace {

/// view's own flags beside the shared ones (JobCli).
struct ViewCommandCli {
    JobCli job;
    double minFps = 20, settleMs = 150, cacheMb = 256;
    bool noPrefetch = false, windowed = false, noHud = false, levels = false;
    int windowWidth = 1280, frames = 0;
    std::string script, screenshot, log;
};

void printSummary(const viewer::ViewerSummary& s) {
    fmt::print(
        "viewed {} frames ({} rendered, {} from the level-{} fallback: mean {:.1f} ms, max {:.1f} "
        "ms)\n",
        s.frames, s.renderedFrames, s.fallbackFrames, s.fallbackLevel, s.meanFallbackMs,
        s.maxFallbackMs);
    fmt::print(
        "  {} refinements in {} steps read {:.2f} MB ({} cache hits, {} misses); prefetch read "
        "{:.2f} MB\n",
        s.refinements, s.refineSteps, double(s.refineStats.bytesRead) / (1024.0 * 1024.0),
        s.refineStats.cacheHits, s.refineStats.cacheMisses,
        double(s.prefetchStats.bytesRead) / (1024.0 * 1024.0));
    fmt::print("  cache holds {:.2f} MB after {} evictions; renderer {} ({})\n",
               double(s.cache.bytesCached) / (1024.0 * 1024.0), s.cache.evictions, s.renderer,
               s.gl);
}

/// Under mpirun: every rank starts the job with the request (cluster::startCluster); then rank 0
/// builds the viewer (the control window) over the front-end's transport, and the others have
/// drawn their tile windows until it quit.
int runClusterView(const node::RenderRequest& request, const viewer::ViewerOptions& o) {
    cluster::ClusterStart start = cluster::startCluster(request);
    if (!start.frontEnd) return start.exitCode;
    // Rank 0: the viewer over the nodes' transport (its errors end the job in guardLaunch).
    cluster::ClusterFrontEnd& fe = *start.frontEnd;
    viewer::Viewer v(*fe.transport, fe.info, fe.manifest, request, o);
    printSummary(v.run());
    return 0;
}

int runView(const ViewCommandCli& c) {
    node::RenderRequest request = resolveJob(c.job);
    request.node.cacheBytes = uint64_t(c.cacheMb * 1024 * 1024);
    request.node.prefetch = !c.noPrefetch;
    resolveJobChannels(c.job, store::Manifest::load(c.job.store), request.job);
    viewer::ViewerOptions o;
    o.minFps = c.minFps;
    o.settleMs = c.settleMs;
    o.windowWidth = c.windowWidth;
    o.hud = !c.noHud;
    o.levelOverlay = c.levels;
    o.frames = c.frames;
    o.script = c.script;
    o.screenshot = c.screenshot;
    o.log = c.log;
    o.besideTileWindows = c.windowed;
    const bool cluster = cluster::launchedRanks() > 1;
    request = viewer::viewerRequest(std::move(request), o, cluster);
    if (cluster) return runClusterView(request, o);

    // One process drives the whole wall in one window (--windowed is for a cluster's per-tile
    // windows; accepted here so that scripts run the same either way).
    store::VolumeStore store(c.job.store);
    viewer::Viewer v(store, request, std::move(o));
    printSummary(v.run());
    return 0;
}

CommandRegistration reg("view", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand("view",
                                      "Interactive viewer: the whole wall in a window (under "
                                      "mpirun: a window per tile on each node, the control window "
                                      "on rank 0); fallback while moving, refinement when still");
    auto c = std::make_shared<ViewCommandCli>();
    addJobOptions(
        sub, c->job,
        {"slice or raycast (key M toggles)", "composite, mip or iso (key O cycles)",
         "Transfer function preset or file (key T cycles the presets)",
         "Max voxels of the fallback texture (default 16M; made coarser until --min-fps holds)",
         "Time between refinement steps after an interaction"});
    sub->add_option("--min-fps", c->minFps,
                    "Frame rate the fallback must reach while the view moves")
        ->check(positiveNumber())
        ->capture_default_str();
    sub->add_option("--settle-ms", c->settleMs,
                    "After a wheel notch, still for this long counts as released")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_option("--cache-mb", c->cacheMb, "Decoded-brick cache in MiB (0: none)")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_flag("--no-prefetch", c->noPrefetch,
                  "Do not prefetch the hull around each tile while idle");
    sub->add_option("--window-width", c->windowWidth, "Width of the wall in the window, pixels")
        ->check(numberAtLeast(16))
        ->capture_default_str();
    sub->add_flag(
        "--windowed", c->windowed,
        "Under mpirun: tile windows laid out as on the wall, scaled, instead of fullscreen");
    sub->add_flag("--no-hud", c->noHud, "Start with the heads-up display off (key H)");
    sub->add_flag("--levels", c->levels, "Start with the level overlay on (key L)");
    sub->add_option("--frames", c->frames, "Exit after this many frames (0: until closed)")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_option("--script", c->script, "Timed input events, JSON (docs/VIEWER.md)");
    sub->add_option("--screenshot", c->screenshot, "Write the whole wall to this PNG at exit");
    sub->add_option("--log", c->log,
                    "Write events as JSON lines (frames, refinement steps, cache, prefetch)");
    return [c] { return cluster::guardLaunch([&] { return runView(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
