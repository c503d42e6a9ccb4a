// voxwall view STORE [--wall W] [view options] [--cache-mb N] [--refine-ms MS] [--script FILE]
// [--frames N] [--screenshot FILE] [--log FILE] [--windowed] — the interactive viewer, on one
// machine or under mpirun (docs/VIEWER.md).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "Command.h"
#include "ViewOptions.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/remote/RemoteServer.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/viewer/Viewer.h"

namespace voxwall::app {
namespace {

/// view's own flags beside the shared ones (JobCli): the viewer's options, which they set
/// directly, the node's cache and prefetch, and the web remote.
struct ViewCommandCli {
    JobCli job;
    viewer::ViewerOptions viewer;
    double cacheMb = 256;
    bool noPrefetch = false;
    std::string remote, remoteTokenFile;
};

/// --remote [HOST:]PORT: the web remote's options, checked on every rank before the job starts
/// (the server starts later, on the front-end only).
remote::RemoteOptions remoteOptions(const ViewCommandCli& c, const node::Job& job,
                                    const store::Manifest& manifest) {
    remote::RemoteOptions r;
    std::string port = c.remote;
    if (const size_t colon = c.remote.rfind(':'); colon != std::string::npos) {
        r.host = c.remote.substr(0, colon);
        port = c.remote.substr(colon + 1);
        if (r.host.size() > 2 && r.host.front() == '[' && r.host.back() == ']')
            r.host = r.host.substr(1, r.host.size() - 2);  // [::1]:8080
    }
    const bool digits =
        !port.empty() && port.size() <= 5 &&
        std::all_of(port.begin(), port.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
    if (!digits || std::stoi(port) > 65535 || r.host.empty())
        throw ValueError(
            fmt::format("--remote: '{}' is not [HOST:]PORT (PORT 0..65535)", c.remote));
    r.port = std::stoi(port);
    // The names key T cycles through: the presets, a --tf file's first.
    r.rules.tfNames = render::TransferFunction::presetNames();
    const std::string& tf = job.tf.name();
    if (std::find(r.rules.tfNames.begin(), r.rules.tfNames.end(), tf) == r.rules.tfNames.end())
        r.rules.tfNames.insert(r.rules.tfNames.begin(), tf);
    if (manifest.interpretation == io::Interpretation::Multichannel)
        r.rules.channelCount = manifest.channelCount();
    return r;
}

/// The web remote's server, started and announced (stdout, one line) when --remote was given;
/// on the front-end only, so the token file need only be there.
std::unique_ptr<remote::RemoteServer> startRemote(const ViewCommandCli& c,
                                                  std::optional<remote::RemoteOptions> r) {
    if (!r) return nullptr;
    if (c.remoteTokenFile.empty()) {
        r->token = remote::randomToken();
    } else {
        std::string t = readTextFile(c.remoteTokenFile);
        while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' '))
            t.pop_back();
        const bool plain = std::all_of(t.begin(), t.end(), [](char ch) {
            return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ||
                   ch == '.' || ch == '~';
        });
        if (t.size() < 16 || t.size() > 256 || !plain)
            fail<FormatError>(c.remoteTokenFile,
                              "the token must be 16 to 256 characters of A-Z a-z 0-9 - _ . ~");
        r->token = t;
    }
    auto server = std::make_unique<remote::RemoteServer>(*r);
    fmt::print("remote: {}\n", server->url());
    std::fflush(stdout);
    return server;
}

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
int runClusterView(const ViewCommandCli& c, const node::RenderRequest& request,
                   viewer::ViewerOptions o,
                   const std::optional<remote::RemoteOptions>& remoteOpts) {
    cluster::ClusterStart start = cluster::startCluster(request);
    if (!start.frontEnd) return start.exitCode;
    // Rank 0: the viewer over the nodes' transport (its errors end the job in guardLaunch).
    cluster::ClusterFrontEnd& fe = *start.frontEnd;
    const auto server = startRemote(c, remoteOpts);
    o.remote = server.get();
    viewer::Viewer v(*fe.transport, fe.info, fe.manifest, request, o);
    printSummary(v.run());
    return 0;
}

int runView(const ViewCommandCli& c) {
    node::RenderRequest request = resolveJob(c.job);
    request.node.cacheBytes = uint64_t(c.cacheMb * 1024 * 1024);
    request.node.prefetch = !c.noPrefetch;
    const store::Manifest manifest = store::Manifest::load(c.job.store);
    resolveJobChannels(c.job, manifest, request.job);
    // Checked on every rank before the job starts; the server runs on the front-end only.
    std::optional<remote::RemoteOptions> remoteOpts;
    if (!c.remote.empty()) remoteOpts = remoteOptions(c, request.job, manifest);
    viewer::ViewerOptions o = c.viewer;
    const bool cluster = cluster::launchedRanks() > 1;
    request = viewer::viewerRequest(std::move(request), o, cluster);
    if (cluster) return runClusterView(c, request, std::move(o), remoteOpts);

    // One process drives the whole wall in one window (--windowed is for a cluster's per-tile
    // windows; accepted here so that scripts run the same either way).
    store::VolumeStore store(c.job.store);
    const auto server = startRemote(c, remoteOpts);
    o.remote = server.get();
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
    sub->add_option("--min-fps", c->viewer.minFps,
                    "Frame rate the fallback must reach while the view moves")
        ->check(positiveNumber())
        ->capture_default_str();
    sub->add_option("--settle-ms", c->viewer.settleMs,
                    "After a wheel notch, still for this long counts as released")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_option("--cache-mb", c->cacheMb, "Decoded-brick cache in MiB (0: none)")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_flag("--no-prefetch", c->noPrefetch,
                  "Do not prefetch the hull around each tile while idle");
    sub->add_option("--window-width", c->viewer.windowWidth,
                    "Width of the wall in the window, pixels")
        ->check(numberAtLeast(16))
        ->capture_default_str();
    sub->add_flag(
        "--windowed", c->viewer.besideTileWindows,
        "Under mpirun: tile windows laid out as on the wall, scaled, instead of fullscreen");
    sub->add_flag_callback(
        "--no-hud", [c] { c->viewer.hud = false; }, "Start with the heads-up display off (key H)");
    sub->add_flag("--levels", c->viewer.levelOverlay, "Start with the level overlay on (key L)");
    sub->add_option("--frames", c->viewer.frames, "Exit after this many frames (0: until closed)")
        ->check(nonNegativeNumber())
        ->capture_default_str();
    sub->add_option("--script", c->viewer.script, "Timed input events, JSON (docs/VIEWER.md)");
    sub->add_option("--screenshot", c->viewer.screenshot,
                    "Write the whole wall to this PNG at exit");
    sub->add_option("--log", c->viewer.log,
                    "Write events as JSON lines (frames, refinement steps, cache, prefetch)");
    sub->add_option("--remote", c->remote,
                    "Serve the web remote on [HOST:]PORT (host 127.0.0.1 by default; on rank 0 "
                    "under mpirun); prints its address with the token");
    sub->add_option("--remote-token-file", c->remoteTokenFile,
                    "The web remote's token from this file (default: 128 random bits)");
    return [c] { return cluster::guardLaunch([&] { return runView(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
