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

struct ViewCommandCli {
    std::string store;
    ViewCli view;
    render::RenderParams params;  // --method, --mode
    std::string tf = "gray";
    double samples = 2.0;
    std::string fallbackBudget;
    double minFps = 20, refineMs = 250, settleMs = 150, cacheMb = 256;
    bool noPrefetch = false, windowed = false, noHud = false, levels = false;
    int windowWidth = 1280, frames = 0;
    std::string script, screenshot, log;
    render::Renderer renderer = render::Renderer::Auto;
    ChannelCli channels;
};

/// A number accepted by `accept` (CLI11's PositiveNumber and NonNegativeNumber let NaN through).
CLI::Validator numberThat(bool (*accept)(double), const std::string& what) {
    return CLI::Validator(
        [accept, what](std::string& text) -> std::string {
            // Not a number: CLI11's own conversion error says so ("Could not convert").
            double v = 0;
            if (!CLI::detail::lexical_cast(text, v) || accept(v)) return {};
            return fmt::format("'{}' {}", text, what);
        },
        "", "");
}
const CLI::Validator kPositive = numberThat([](double v) { return v > 0; }, "must be positive");
const CLI::Validator kNonNegative = numberThat([](double v) { return v >= 0; }, "must be >= 0");
const CLI::Validator kAtLeast16 = numberThat([](double v) { return v >= 16; }, "must be >= 16");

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

/// Under mpirun: the request every rank starts the job with (cluster::startCluster); then rank 0
/// builds the viewer (the control window) over the front-end's transport, and the others have
/// drawn their tile windows until it quit.
int runClusterView(const ViewCommandCli& c, const viewer::ViewerOptions& o) {
    const double factor = viewer::controlWindowFactor(o);
    node::RenderRequest r;
    auto& job = r.job;
    job.storeDir = c.store;
    job.wall = o.wall;
    job.view = o.view;
    job.plan = o.plan;
    job.tf = render::TransferFunction::resolve(o.tf);
    job.options.params = o.params;
    job.options.fallbackBudget = o.fallbackBudget;
    // Windowed: tiles drawn at the windows' size; fullscreen: at the monitors' own resolution.
    job.options.scale = c.windowed ? factor : 1.0;
    job.writeTiles = false;
    job.renderer = o.renderer;
    job.channels = o.channels;
    job.channelWindows = o.channelWindows;
    r.cluster.refineMs = o.refineMs;
    // The nodes send their tiles scaled to the control window's mosaic.
    r.cluster.mosaicWidth =
        c.windowed ? 1 << 30 : std::max(1, int(std::lround(factor * o.wall.canvasPx()[0])));
    r.cluster.windows = {true, c.windowed, factor};
    r.cluster.cacheBytes = o.cacheBytes;
    r.cluster.prefetch = o.prefetch;
    // Every rank starts the job; the nodes return when the front-end has quit.
    cluster::ClusterStart start = cluster::startCluster(r);
    if (!start.frontEnd) return start.exitCode;
    // Rank 0: the viewer over the nodes' transport (its errors end the job in guardLaunch).
    cluster::ClusterFrontEnd& fe = *start.frontEnd;
    viewer::Viewer v(*fe.transport, fe.info, fe.manifest, o, job.options.scale,
                     r.cluster.mosaicWidth);
    printSummary(v.run());
    return 0;
}

int runView(const ViewCommandCli& c) {
    viewer::ViewerOptions o;
    o.wall = resolveWall(c.view);
    o.view = resolveView(c.view);
    o.plan = resolvePlanOptions(c.view);
    o.params.method = c.params.method;
    o.params.mode = c.params.mode;
    if (!(c.samples > 0 && c.samples <= 16))
        throw ValueError(fmt::format("--samples: {} is not in (0, 16]", c.samples));
    o.params.samplesPerVoxel = c.samples;
    o.tf = c.tf;
    if (!c.fallbackBudget.empty())
        o.fallbackBudget = parseVoxelCount("--fallback-budget", c.fallbackBudget);
    o.minFps = c.minFps;
    o.refineMs = c.refineMs;
    o.settleMs = c.settleMs;
    o.cacheBytes = uint64_t(c.cacheMb * 1024 * 1024);
    o.prefetch = !c.noPrefetch;
    o.windowWidth = c.windowWidth;
    o.hud = !c.noHud;
    o.levelOverlay = c.levels;
    o.frames = c.frames;
    o.script = c.script;
    o.screenshot = c.screenshot;
    o.log = c.log;

    o.besideTileWindows = c.windowed;
    o.renderer = c.renderer;
    const auto channels =
        resolveChannels(c.channels, o.view, store::Manifest::load(c.store), c.store);
    o.channels = channels.view;
    o.channelWindows = channels.windows;
    if (cluster::launchedRanks() > 1) return runClusterView(c, o);

    // One process drives the whole wall in one window (--windowed is for a cluster's per-tile
    // windows; accepted here so that scripts run the same either way).
    store::VolumeStore store(c.store);
    viewer::Viewer v(store, std::move(o));
    printSummary(v.run());
    return 0;
}

CommandRegistration reg("view", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand("view",
                                      "Interactive viewer: the whole wall in a window (under "
                                      "mpirun: a window per tile on each node, the control window "
                                      "on rank 0); fallback while moving, refinement when still");
    auto c = std::make_shared<ViewCommandCli>();
    sub->add_option("STORE", c->store, "Store folder (made by voxwall convert)")->required();
    addViewOptions(sub, c->view);
    addMethodModeOptions(sub, c->params, "slice or raycast (key M toggles)",
                         "composite, mip or iso (key O cycles)");
    sub->add_option("--tf", c->tf, "Transfer function preset or file (key T cycles the presets)")
        ->capture_default_str();
    sub->add_option("--samples", c->samples, "Samples per voxel edge of the rendered level")
        ->capture_default_str();
    sub->add_option(
        "--fallback-budget", c->fallbackBudget,
        "Max voxels of the fallback texture (default 16M; made coarser until --min-fps holds)");
    sub->add_option("--min-fps", c->minFps,
                    "Frame rate the fallback must reach while the view moves")
        ->check(kPositive)
        ->capture_default_str();
    sub->add_option("--refine-ms", c->refineMs,
                    "Time between refinement steps after an interaction")
        ->check(kNonNegative)
        ->capture_default_str();
    sub->add_option("--settle-ms", c->settleMs,
                    "After a wheel notch, still for this long counts as released")
        ->check(kNonNegative)
        ->capture_default_str();
    sub->add_option("--cache-mb", c->cacheMb, "Decoded-brick cache in MiB (0: none)")
        ->check(kNonNegative)
        ->capture_default_str();
    sub->add_flag("--no-prefetch", c->noPrefetch,
                  "Do not prefetch the hull around each tile while idle");
    sub->add_option("--window-width", c->windowWidth, "Width of the wall in the window, pixels")
        ->check(kAtLeast16)
        ->capture_default_str();
    sub->add_flag(
        "--windowed", c->windowed,
        "Under mpirun: tile windows laid out as on the wall, scaled, instead of fullscreen");
    addRendererOption(sub, c->renderer);
    sub->add_flag("--no-hud", c->noHud, "Start with the heads-up display off (key H)");
    sub->add_flag("--levels", c->levels, "Start with the level overlay on (key L)");
    sub->add_option("--frames", c->frames, "Exit after this many frames (0: until closed)")
        ->check(kNonNegative)
        ->capture_default_str();
    sub->add_option("--script", c->script, "Timed input events, JSON (docs/VIEWER.md)");
    sub->add_option("--screenshot", c->screenshot, "Write the whole wall to this PNG at exit");
    sub->add_option("--log", c->log,
                    "Write events as JSON lines (frames, refinement steps, cache, prefetch)");
    addChannelOptions(sub, c->channels);
    return [c] { return cluster::guardLaunch([&] { return runView(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
