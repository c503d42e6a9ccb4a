// Viewer.cpp — the front-end's loop: input, frame states, the fallback's calibration, the
// refinement clock, the window's mosaic and HUD, the event log.
#include "voxwall/viewer/Viewer.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <deque>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "Hud.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/display/GlfwWindow.h"
#include "voxwall/display/ImagePresenter.h"
#include "voxwall/display/WallMosaic.h"
#include "voxwall/node/LocalTransport.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/node/RefinementClock.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/viewer/EventLog.h"
#include "voxwall/viewer/InputScript.h"
#include "voxwall/viewer/Interaction.h"

namespace voxwall::viewer {

namespace {

constexpr double kIdleFrameMs = 1000.0 / 60;  // present at most this often when nothing changes
/// At rest the nodes still get a frame this often: their windows stay responsive, and their
/// prefetch progress reaches the HUD. The frame is the last one, which the nodes reuse.
constexpr double kHeartbeatMs = 200;
/// The web remote gets the picture at most this often while it changes, the state at least
/// every kRemoteStateMs (frame rate, loading).
constexpr double kRemoteFrameMs = 100;
constexpr double kRemoteStateMs = 500;
/// A drag from the web remote with no event for this long was lost (a closed page): released.
constexpr double kRemoteDragLostMs = 2000;

/// The options' contract (the command's validators check the flags, once, with their names).
void checkOptions(const node::RenderRequest& r, const ViewerOptions& o) {
    VOXWALL_CHECK(o.minFps > 0);
    VOXWALL_CHECK(r.job.refineMs >= 0);
    VOXWALL_CHECK(o.windowWidth >= 16);
}

}  // namespace

double controlWindowFactor(const wall::Wall& wall, const ViewerOptions& options) {
    return std::min(1.0, double(options.windowWidth) / wall.canvasPx()[0]);
}

node::RenderRequest viewerRequest(node::RenderRequest r, const ViewerOptions& o, bool cluster) {
    const double factor = controlWindowFactor(r.job.wall, o);
    const bool windowed = !cluster || o.besideTileWindows;
    // Windowed: tiles drawn at the windows' size; fullscreen: at the monitors' own resolution.
    r.job.scale = windowed ? factor : 1.0;
    // The nodes send their tiles scaled to the control window's mosaic.
    r.outputs.mosaicWidth =
        windowed ? 1 << 30 : std::max(1, int(std::lround(factor * r.job.wall.canvasPx()[0])));
    r.outputs.writeTiles = false;
    r.node.windows = {cluster, cluster && o.besideTileWindows, factor};
    return r;
}

/// One machine: this process is the render node too.
struct Viewer::Local {
    std::unique_ptr<node::NodeRenderer> node;
    std::unique_ptr<node::LocalTransport> transport;
    node::NodesInfo info;

    Local(store::VolumeStore& store, const node::RenderRequest& r) {
        node = std::make_unique<node::NodeRenderer>(
            store, r.job, node::nodeConfig(r, node::pickedTiles(r.job.wall, {})));
        transport = std::make_unique<node::LocalTransport>(*node);
        info.ranks = 1;
        info.fallbackLevel = node->fallbackLevel();
        info.gl = node->glDescription();
        info.renderer = std::string(render::rendererName(node->renderer()));
    }
};

struct Viewer::Impl {
    Impl(node::FrameTransport& transport, const node::NodesInfo& info,
         const store::Manifest& manifest, const node::RenderRequest& request,
         ViewerOptions options);

    ViewerSummary run();
    void calibrateFallback();
    void handle(const InputEvent& e, double now);
    /// Sends the frame (unless nothing changed and a heartbeat is not due); true if sent.
    bool frame(double now);
    node::NodeReport sendFrame(node::FrameState st, double* ms);
    void released(double now);
    void compose();
    std::string statusLine() const;
    void drawHud(render::Image& img);
    /// The web remote: its changes, applied as the window's input is; the picture and state.
    void applyRemote(double now);
    void publishRemote(double now);
    nlohmann::json remoteState() const;
    render::Image wallPicture() const {
        return in.levelOverlay ? mosaic.levelsImage(manifest.maxLevel()) : mosaic.wallImage();
    }
    void screenshot(const std::filesystem::path& file, bool wholeWindow);
    InputScript::Status status() const {
        InputScript::Status st;
        st.refined = !in.interacting && !in.dragging && !refining && clock.refined();
        st.idle = st.refined && !nodes.loading && !nodes.prefetching;
        st.remoteChanges = remoteChanges;
        return st;
    }
    double fps() const {
        if (presentTimes.size() < 2) return 0;
        return 1000.0 * double(presentTimes.size() - 1) /
               std::max(1e-3, presentTimes.back() - presentTimes.front());
    }
    int fallbackLevel() const { return nodes.fallbackLevel; }

    node::FrameTransport& transport;
    const node::NodesInfo info;
    const store::Manifest& manifest;
    const node::RenderRequest request;
    const node::Job& job = request.job;
    const ViewerOptions o;
    EventLog log;
    std::optional<InputScript> script;
    Interaction in;
    node::RefinementClock clock;
    display::WallMosaic mosaic;
    std::unique_ptr<display::GlfwWindow> window;
    std::unique_ptr<display::ImagePresenter> presenter;
    int wallW = 1, wallH = 1, stripH = 0, textScale = 1;

    // Frames sent.
    int64_t frameNo = 0;
    bool tfDirty = true, paramsDirty = true, channelsDirty = true;
    std::optional<uint64_t> fallbackBudget;  ///< to send (calibration)
    /// What the last frame sent: the same again (and nothing else changed) is a heartbeat.
    struct SentFrame {
        view::ViewParams view;
        bool interacting = false;
        int targetLevel = 0;
        bool operator==(const SentFrame&) const = default;
    };
    std::optional<SentFrame> lastKey;
    double lastFrameMs = -1e9, lastRenderMs = 0;
    std::vector<node::TilePacket> tiles;
    node::NodeStats nodes, atRelease, atStep;
    // The refinement after a release: started once the nodes have planned the still view.
    bool refining = false, refineStarted = false;
    int shownTarget = INT_MAX;  ///< the finest target drawn since the release
    double releaseMs = 0;

    ViewerSummary summary;
    double fallbackMsSum = 0;
    std::deque<double> presentTimes;
    render::Image composed;
    bool composeDirty = true;

    // The web remote.
    std::optional<std::array<double, 2>> tfWindow;  ///< replaces the TF's window when set
    double tfOpacity = 1;                           ///< scales the TF's alpha
    uint64_t remoteApplied = 0, remoteChanges = 0;  ///< the last change's id; how many
    bool remoteDrag = false, remotePictureDirty = true;
    double lastRemoteInputMs = 0, lastPublishMs = -1e9;
    uint64_t publishedApplied = 0;
};

Viewer::Impl::Impl(node::FrameTransport& t, const node::NodesInfo& i, const store::Manifest& m,
                   const node::RenderRequest& r, ViewerOptions options)
    : transport(t),
      info(i),
      manifest(m),
      request(r),
      o(std::move(options)),
      in(job.view, job.params, job.tf.name(), o.settleMs, o.hud, o.levelOverlay),
      clock(i.fallbackLevel, job.refineMs),
      mosaic(job.wall, job.scale, r.outputs.mosaicWidth) {
    checkOptions(request, o);
    if (manifest.interpretation == io::Interpretation::Multichannel)
        in.channelCount = manifest.channelCount();
    in.channels = job.channels;
    // Bad scripts and log paths fail before a window opens.
    if (!o.script.empty()) script = InputScript::load(o.script);
    log.open(o.log);
    nodes.fallbackLevel = info.fallbackLevel;
    const render::Image wall = mosaic.wallImage();
    wallW = wall.width;
    wallH = wall.height;
    // The strip WallMosaic::levelsImage adds for its legend, so both pictures fit.
    stripH = (display::bitmapTextHeight() + 6) * std::max(1, wallW / 600) * 2;
    textScale = wallW >= 1200 ? 2 : 1;
    display::WindowPlacement place;
    if (o.besideTileWindows) place.position = std::array<int, 2>{wallW + 16, 0};
    window = std::make_unique<display::GlfwWindow>(
        wallW, wallH + stripH,
        info.ranks > 1 ? fmt::format("voxwall view: {} wall, {} ranks", job.wall.name, info.ranks)
                       : fmt::format("voxwall view: {}", job.wall.name),
        place);
    presenter = std::make_unique<display::ImagePresenter>();
    in.attach(*window, double(wallH) / (wallH + stripH));
    summary.gl = info.gl;
    summary.renderer = info.renderer;
    log.write("start", {{"wall", job.wall.name},
                        {"tiles", job.wall.tiles.size()},
                        {"ranks", info.ranks},
                        {"window", {wallW, wallH + stripH}},
                        {"factor", mosaic.factor()},
                        {"renderer", info.renderer},
                        {"gl", info.gl},
                        {"control", window->description()},
                        {"levels", manifest.maxLevel()},
                        {"cacheBytes", request.node.cacheBytes},
                        {"refineMs", job.refineMs},
                        {"assignment", info.assignment}});
    spdlog::info("view: {} wall ({} tiles) in a {}x{} window ({:.3f} of its pixels), {}{}",
                 job.wall.name, job.wall.tiles.size(), wallW, wallH + stripH, mosaic.factor(),
                 info.gl, info.ranks > 1 ? fmt::format(", {} render nodes", info.ranks - 1) : "");
}

node::NodeReport Viewer::Impl::sendFrame(node::FrameState st, double* ms) {
    st.frame = frameNo++;
    // The job's TF (with its window and opacity) until a key picks a preset; the web remote's
    // window and opacity on top.
    if (tfDirty) {
        render::TransferFunction tf =
            in.tfName() == job.tf.name() ? job.tf : render::TransferFunction::resolve(in.tfName());
        if (tfWindow) tf.setWindow((*tfWindow)[0], (*tfWindow)[1]);
        if (tfOpacity != 1) tf.scaleOpacity(tfOpacity);
        st.tf = std::move(tf);
    }
    if (paramsDirty) {
        st.method = in.params.method;
        st.mode = in.params.mode;
    }
    st.fallbackBudget = fallbackBudget;
    if (channelsDirty) st.channels = in.channels;
    const Stopwatch frameTime;
    const node::NodeReport report = transport.runFrame(st);
    node::FrameTiles got = transport.collectTiles();
    *ms = frameTime.ms();
    tfDirty = paramsDirty = channelsDirty = false;
    fallbackBudget.reset();
    // Prefetch finished on some node since the last frame: what it read.
    const store::ReadStats pre = got.nodes.prefetch - nodes.prefetch;
    if (pre.bytesRead > 0 || pre.bricksRead > 0 || got.nodes.cacheFull != nodes.cacheFull) {
        log.write("prefetch", {{"refinement", summary.refinements},
                               {"stats", hud::statsJson(pre)},
                               {"cacheFull", got.nodes.cacheFull},
                               {"evictions", got.nodes.evictions - nodes.evictions},
                               {"bytesCached", got.nodes.cacheBytes}});
        spdlog::info("prefetch: read {} in {} bricks; caches hold {}{}",
                     hud::megabytes(pre.bytesRead), pre.bricksRead,
                     hud::megabytes(got.nodes.cacheBytes),
                     got.nodes.cacheFull ? " (full: stopped)" : "");
    }
    nodes = got.nodes;
    tiles = std::move(got.tiles);
    return report;
}

void Viewer::Impl::calibrateFallback() {
    // Whole-wall fallback frames around the start-up view, coarser until they meet --min-fps
    // (paper 5.2: the fallback is chosen for a minimum frame rate while moving). Measured as a
    // drag draws them, each frame a new view (a degree apart), the slower of two, ending at the
    // start-up view.
    for (;;) {
        node::FrameState st;
        st.interacting = true;
        st.targetLevel = fallbackLevel();
        double ms = 0, slowest = 0;
        for (int i = 2; i >= 0; --i) {
            st.view = in.view;
            st.view.rotateDeg.y += i;
            sendFrame(st, &ms);
            if (i < 2) slowest = std::max(slowest, ms);  // the first warms shaders and driver
        }
        ms = slowest;
        const int level = fallbackLevel();
        // 10% left for what a drag adds on top (on 2 cores: the nodes' loader working beside
        // the renderer; measured: drag frames 5-15% over these).
        const bool ok = ms <= 0.9 * 1000.0 / o.minFps;
        const bool last = level >= manifest.maxLevel();
        log.write(
            "fallback",
            {{"level", level}, {"frameMs", ms}, {"minFps", o.minFps}, {"accepted", ok || last}});
        spdlog::info("fallback texture: level {}; a wall frame takes {:.1f} ms{}", level, ms,
                     ok ? "" : fmt::format(" (over 0.9/{} s)", o.minFps));
        if (ok || last) break;
        fallbackBudget = uint64_t(manifest.levelDims(level + 1).product());
    }
    summary.fallbackLevel = fallbackLevel();
    clock = node::RefinementClock(fallbackLevel(), job.refineMs);
    for (const auto& p : tiles)
        mosaic.place(p.frame.col, p.frame.row, p.frame.image, p.frame.level);
}

void Viewer::Impl::handle(const InputEvent& e, double now) {
    const auto c = in.apply(e, now, double(wallW) / wallH, summary.frames);
    if (c.began) {
        refining = false;
        log.write("interaction", {{"frame", summary.frames}});
    }
    if (c.tf) tfDirty = true;
    if (c.params) paramsDirty = true;
    if (c.channels) channelsDirty = composeDirty = true;
    if (c.display) composeDirty = remotePictureDirty = true;
    if (c.key) log.write("key", in.keyState(e.key));
}

void Viewer::Impl::released(double now) {
    in.refining();
    clock.interact(now);  // refineMs counts from the release
    refining = true;
    refineStarted = false;
    shownTarget = INT_MAX;
    releaseMs = now;
    atRelease = atStep = nodes;
    ++summary.refinements;
}

bool Viewer::Impl::frame(double now) {
    node::FrameState st;
    st.view = in.view;
    st.interacting = in.interacting;
    st.targetLevel = clock.target();
    const SentFrame key{st.view, st.interacting, st.targetLevel};
    const bool same = !tfDirty && !paramsDirty && !channelsDirty && key == lastKey;
    // At rest (nothing changed, the clock has nothing to step): heartbeats only.
    if (same && (in.interacting || clock.refined()) && now - lastFrameMs < kHeartbeatMs)
        return false;
    double ms = 0;
    const node::NodeReport report = sendFrame(st, &ms);
    lastKey = key;
    lastFrameMs = now;
    if (same) {
        // A heartbeat, or waiting for loads: the same picture (the nodes reused theirs).
    } else {
        for (const auto& p : tiles)
            mosaic.place(p.frame.col, p.frame.row, p.frame.image, p.frame.level);
        composeDirty = remotePictureDirty = true;
        lastRenderMs = ms;
        const bool fallback = st.interacting || st.targetLevel >= fallbackLevel();
        ++summary.renderedFrames;
        if (fallback) {
            ++summary.fallbackFrames;
            fallbackMsSum += ms;
            summary.maxFallbackMs = std::max(summary.maxFallbackMs, ms);
        }
        log.write("frame", {{"frame", summary.frames},
                            {"shown", fallback ? "fallback" : "tiles"},
                            {"level", fallback ? fallbackLevel() : st.targetLevel},
                            {"target", st.targetLevel},
                            {"dragging", in.dragging},
                            {"interacting", st.interacting},
                            {"ms", ms}});
    }
    if (st.interacting) return true;
    const int finest = std::clamp(report.finestLevel, 0, fallbackLevel());
    if (refining && !refineStarted) {
        // The nodes have planned the still view: now the levels to come are known.
        refineStarted = true;
        const int start = std::max(fallbackLevel() - 1, finest);
        log.write("refine-start", {{"refinement", summary.refinements},
                                   {"frame", summary.frames},
                                   {"startLevel", start},
                                   {"finest", finest},
                                   {"view", in.view.toJson()}});
        spdlog::info("released: refining from level {} to {}", start, finest);
    }
    const bool fallback = st.targetLevel >= fallbackLevel();
    if (refining && !fallback && st.targetLevel < shownTarget) {
        // A refinement step, drawn on every tile of every node in this frame.
        shownTarget = st.targetLevel;
        ++summary.refineSteps;
        nlohmann::json levels = nlohmann::json::array();
        for (const auto& p : tiles)
            levels.push_back(p.frame.level ? nlohmann::json(*p.frame.level)
                                           : nlohmann::json(nullptr));
        const store::ReadStats read = nodes.refine - atStep.refine;
        atStep = nodes;
        log.write("refine", {{"refinement", summary.refinements},
                             {"frame", summary.frames},
                             {"level", st.targetLevel},
                             {"tileLevels", std::move(levels)},
                             {"stats", hud::statsJson(read)},
                             {"ms", ms},
                             {"sinceReleaseMs", now - releaseMs}});
        spdlog::info("refine: level {}: cache hits {}, misses {}, read {} in {} bricks",
                     st.targetLevel, read.cacheHits, read.cacheMisses,
                     hud::megabytes(read.bytesRead), read.bricksRead);
    }
    clock.update(now, report.readyForNext, report.finestLevel);
    if (refining && clock.refined() && clock.target() >= st.targetLevel) {
        const store::ReadStats read = nodes.refine - atRelease.refine;
        log.write("refined", {{"refinement", summary.refinements},
                              {"level", st.targetLevel},
                              {"stats", hud::statsJson(read)},
                              {"sinceReleaseMs", now - releaseMs}});
        spdlog::info("refined in {:.0f} ms: read {} ({} cache hits, {} misses)", now - releaseMs,
                     hud::megabytes(read.bytesRead), read.cacheHits, read.cacheMisses);
        refining = false;
    }
    return true;
}

std::string Viewer::Impl::statusLine() const {
    const int f = fallbackLevel(), target = clock.target();
    // A fallback at level 0 is the whole volume at its finest: no stand-in.
    if (in.interacting) return fmt::format("{} L{}  MOVING", f > 0 ? "FALLBACK" : "LEVEL", f);
    if (clock.refined())
        return fmt::format("LEVEL {}  DONE{}", std::min(target, f),
                           nodes.prefetching ? "  PREFETCHING" : "");
    if (target >= f) return fmt::format("FALLBACK L{}  LOADING L{}", f, target - 1);
    return fmt::format("LEVEL {}  LOADING L{}", target, target - 1);
}

void Viewer::Impl::drawHud(render::Image& img) {
    const int sc = textScale;
    const int target = clock.target();
    std::vector<std::string> lines;
    lines.push_back(statusLine());
    lines.push_back(fmt::format("FPS {:.1f}  FRAME {:.1f} MS{}", fps(), lastRenderMs,
                                info.ranks > 1 ? fmt::format("  {} RANKS", info.ranks) : ""));
    lines.push_back(
        hud::upper(fmt::format("{}  {}  TF {}  {}", render::methodName(in.params.method),
                               render::modeName(in.params.mode), in.tfName(), info.renderer)));
    lines.push_back(fmt::format("CACHE HITS {}  MISSES {}  READ {}", nodes.refine.cacheHits,
                                nodes.refine.cacheMisses, hud::megabytes(nodes.refine.bytesRead)));
    lines.push_back(fmt::format("CACHE {} / {}  PREFETCH {}", hud::megabytes(nodes.cacheBytes),
                                hud::megabytes(nodes.cacheLimit),
                                hud::megabytes(nodes.prefetch.bytesRead)));
    // A colour or multichannel store: its channels, a swatch of each channel's colour, which
    // are shown, and the active one, as keys 1-9, C, V, B change them.
    std::vector<std::pair<size_t, render::Rgba8>> swatches;
    if (manifest.channelCount() > 1) {
        const bool multi = in.channelCount > 0;
        lines.push_back(hud::upper(
            multi ? fmt::format("{} CHANNELS  BLEND {}", manifest.channelCount(),
                                render::blendName(in.channels.blend))
                  : fmt::format("{} ({} CHANNELS)", io::toString(manifest.interpretation),
                                manifest.channelCount())));
        for (int k = 0; multi && k < manifest.channelCount(); ++k) {
            const auto& ch = manifest.channels[size_t(k)];
            swatches.emplace_back(lines.size(),
                                  render::Rgba8{ch.colour[0], ch.colour[1], ch.colour[2], 255});
            // The bitmap font has letters, digits and - . : / % ( ) , = x: no '#' or '>'.
            lines.push_back(hud::upper(fmt::format(
                "    {}{} {} {}{}", k < 9 ? fmt::format("{} ", k + 1) : std::string("  "), ch.name,
                store::colourText(ch.colour).substr(1), in.channels.shown(k) ? "ON" : "OFF",
                k == in.channels.active ? "  ACTIVE" : "")));
        }
    }
    if (!in.levelOverlay) {  // the overlay labels every tile already
        const double k = mosaic.factor();
        const bool loadingNow = !in.interacting && !clock.refined();
        for (const auto& p : tiles) {
            const auto px = job.wall.tileRectPx(job.wall.tile(p.frame.col, p.frame.row));
            const int x = int(std::lround(px.x * k)), y = int(std::lround(px.y * k));
            const int w = int(std::lround(px.right() * k)) - x;
            const hud::TileState ts =
                hud::tileState(p.frame.level, p.frame.fallback, p.frame.finest, loadingNow, target);
            std::string label = ts.label;
            const bool loading = ts.loading;
            if (loading) {
                const std::string full = fmt::format("{} (L{})", label, target - 1);
                if (display::bitmapTextWidth(full, sc) + 6 * sc <= w) label = full;
            }
            hud::tileLabel(img, x, y, label,
                           loading         ? hud::kLoading
                           : p.frame.level ? hud::kText
                                           : hud::kDim,
                           sc);
        }
    }
    hud::box(img, lines, sc);
    for (const auto& [line, colour] : swatches) hud::swatch(img, line, colour, sc);
}

void Viewer::Impl::applyRemote(double now) {
    for (remote::Change& c : o.remote->drain()) {
        for (const remote::PointerEvent& p : c.input) {
            using PK = remote::PointerEvent::Kind;
            InputEvent e;
            e.kind = p.kind == PK::Press     ? InputEvent::Kind::Press
                     : p.kind == PK::Release ? InputEvent::Kind::Release
                     : p.kind == PK::Move    ? InputEvent::Kind::Move
                                             : InputEvent::Kind::Wheel;
            e.button = p.right ? InputEvent::Button::Right : InputEvent::Button::Left;
            e.pos = {p.x, p.y};
            e.wheel = p.notches;
            if (p.kind == PK::Press) remoteDrag = true;
            if (p.kind == PK::Release) remoteDrag = false;
            lastRemoteInputMs = now;
            handle(e, now);
        }
        if (c.reset) {
            InputEvent e;
            e.kind = InputEvent::Kind::Key;
            e.key = 'r';
            handle(e, now);
        }
        // The view's own keys through the --view file's reader, onto the current view.
        nlohmann::json merged = in.view.toJson();
        bool viewKeys = false;
        for (const auto& [key, value] : c.view.items()) {
            if (key == "channels") {
                uint32_t visible = 0;
                for (const auto& k : value) visible |= 1u << k.get<int>();
                in.channels.visible = visible;
                channelsDirty = composeDirty = true;
            } else if (key == "blend") {
                in.channels.blend =
                    render::parseBlend(value.get<std::string>()).value_or(in.channels.blend);
                channelsDirty = composeDirty = true;
            } else if (key != "format") {
                merged[key] = value;
                viewKeys = true;
            }
        }
        if (viewKeys) {
            try {
                const auto moved = in.jumpTo(view::ViewParams::fromJson(merged, "request"), now);
                if (moved.began) {
                    refining = false;
                    log.write("interaction", {{"frame", summary.frames}});
                }
            } catch (const FormatError& e) {  // valid alone, not with the current view
                spdlog::warn("remote: {}", e.what());
            }
        }
        if (c.tf) {
            const auto it = std::find(in.tfNames.begin(), in.tfNames.end(), *c.tf);
            if (it != in.tfNames.end()) in.tfIndex = size_t(it - in.tfNames.begin());
            tfDirty = true;
        }
        if (c.window) tfWindow = c.window;
        if (c.clearWindow) tfWindow.reset();
        if (c.opacity) tfOpacity = *c.opacity;
        if (c.window || c.clearWindow || c.opacity) tfDirty = true;
        if (c.method) {
            in.params.method = *c.method;
            paramsDirty = true;
        }
        if (c.mode) {
            in.params.mode = *c.mode;
            paramsDirty = true;
        }
        remoteApplied = c.id;
        ++remoteChanges;
        // state: the frame state that carries the change to every node.
        const double queuedMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c.received)
                .count();
        log.write(
            "remote",
            {{"id", c.id}, {"frame", summary.frames}, {"state", frameNo}, {"queuedMs", queuedMs}});
    }
    // A page closed in the middle of a drag sends no release: let go after a while.
    if (remoteDrag && in.dragging && now - lastRemoteInputMs > kRemoteDragLostMs) {
        remoteDrag = false;
        InputEvent e;
        e.kind = InputEvent::Kind::Release;
        handle(e, now);
    }
}

nlohmann::json Viewer::Impl::remoteState() const {
    using nlohmann::json;
    const auto canvas = job.wall.canvasPx();
    json layout = json::array();
    json tileState = json::array();
    const bool loadingNow = !in.interacting && !clock.refined();
    const int target = clock.target();
    for (const auto& p : tiles) {
        const auto r = job.wall.tileRectPx(job.wall.tile(p.frame.col, p.frame.row));
        layout.push_back(
            {{"col", p.frame.col},
             {"row", p.frame.row},
             {"rect",
              {r.x / canvas[0], r.y / canvas[1], r.width / canvas[0], r.height / canvas[1]}}});
        const hud::TileState ts =
            hud::tileState(p.frame.level, p.frame.fallback, p.frame.finest, loadingNow, target);
        tileState.push_back({{"col", p.frame.col},
                             {"row", p.frame.row},
                             {"level", p.frame.level ? json(*p.frame.level) : json(nullptr)},
                             {"fallback", ts.fallback},
                             {"finest", p.frame.finest},
                             {"loading", ts.loading},
                             {"label", ts.label}});
    }
    const InputScript::Status st = status();
    json j{{"view", in.view.toJson()},
           {"tf",
            {{"name", in.tfName()},
             {"names", in.tfNames},
             {"window", tfWindow ? json(*tfWindow) : json(nullptr)},
             {"opacity", tfOpacity}}},
           {"method", render::methodName(in.params.method)},
           {"mode", render::modeName(in.params.mode)},
           {"status", statusLine()},
           {"interacting", in.interacting},
           {"refined", st.refined},
           {"idle", st.idle},
           {"fallbackLevel", fallbackLevel()},
           {"target", target},
           {"tiles", std::move(tileState)},
           {"fps", fps()},
           {"frameMs", lastRenderMs},
           {"frame", summary.frames},
           {"applied", remoteApplied},
           {"renderer", info.renderer},
           {"ranks", info.ranks},
           {"wall",
            {{"name", job.wall.name},
             {"width", wallW},
             {"height", wallH},
             {"tiles", std::move(layout)}}}};
    if (in.channelCount > 0) {
        json list = json::array();
        for (int k = 0; k < in.channelCount; ++k) {
            const auto& ch = manifest.channels[size_t(k)];
            list.push_back({{"name", ch.name},
                            {"colour", store::colourText(ch.colour)},
                            {"shown", in.channels.shown(k)}});
        }
        j["channels"] = {{"list", std::move(list)},
                         {"active", in.channels.active},
                         {"blend", render::blendName(in.channels.blend)}};
    }
    return j;
}

void Viewer::Impl::publishRemote(double now) {
    const bool changed = remotePictureDirty || remoteApplied != publishedApplied;
    if (now - lastPublishMs < kRemoteFrameMs) return;
    if (!changed && now - lastPublishMs < kRemoteStateMs) return;
    std::shared_ptr<const render::Image> picture;
    if (remotePictureDirty) picture = std::make_shared<const render::Image>(wallPicture());
    o.remote->publish(remoteState(), std::move(picture));
    remotePictureDirty = false;
    publishedApplied = remoteApplied;
    lastPublishMs = now;
}

void Viewer::Impl::compose() {
    composed = hud::window(wallPicture(), wallH, stripH, !in.levelOverlay);
    if (in.hud) drawHud(composed);
    composeDirty = false;
}

void Viewer::Impl::screenshot(const std::filesystem::path& file, bool wholeWindow) {
    render::writePng(file, wholeWindow ? composed : wallPicture());
    log.write("screenshot", {{"file", file.string()},
                             {"frame", summary.frames},
                             {"fallback", in.interacting},
                             {"window", wholeWindow}});
    spdlog::info("screenshot: {}", file.string());
}

ViewerSummary Viewer::Impl::run() {
    calibrateFallback();
    in.startSettled();  // the start-up view counts as a finished interaction
    while (!in.quit && !window->shouldClose()) {
        const double now = log.nowMs();
        window->pollEvents();
        std::vector<InputEvent> events = in.takePending();
        if (script) {
            auto scripted = script->poll(now / 1000.0, status());
            events.insert(events.end(), scripted.begin(), scripted.end());
        }
        for (const auto& e : events) handle(e, now);
        if (o.remote) applyRemote(now);
        if (in.settled(now)) released(now);
        if (in.interacting) clock.interact(now);
        frame(now);

        if (in.hud) composeDirty = true;  // fps and loading state change between frames
        if (composeDirty) compose();
        for (const auto& [file, whole] : in.screenshots) screenshot(file, whole);
        in.screenshots.clear();
        if (o.remote) publishRemote(now);
        window->makeCurrent();  // a local node renders in a context of its own
        const auto fb = window->framebufferSize();
        presenter->present(composed, fb[0], fb[1]);
        window->swapBuffers();
        ++summary.frames;
        presentTimes.push_back(log.nowMs());
        while (presentTimes.size() > 2 && presentTimes.back() - presentTimes.front() > 1000)
            presentTimes.pop_front();
        if (o.frames > 0 && summary.frames >= o.frames) break;
        // Nothing moving and nothing to draw: do not spin the (shared) CPU.
        const double spent = log.nowMs() - now;
        if (!in.dragging && spent < kIdleFrameMs)
            std::this_thread::sleep_for(
                std::chrono::duration<double, std::milli>(kIdleFrameMs - spent));
    }
    if (!o.screenshot.empty()) screenshot(o.screenshot, false);
    transport.finish();
    auto& s = summary;
    s.meanFallbackMs = s.fallbackFrames ? fallbackMsSum / s.fallbackFrames : 0;
    s.refineStats = nodes.refine;
    s.prefetchStats = nodes.prefetch;
    s.cache.bytesCached = nodes.cacheBytes;
    s.cache.evictions = nodes.evictions;
    log.write("exit", {{"frames", s.frames},
                       {"renderedFrames", s.renderedFrames},
                       {"fallbackFrames", s.fallbackFrames},
                       {"maxFallbackMs", s.maxFallbackMs},
                       {"meanFallbackMs", s.meanFallbackMs},
                       {"refinements", s.refinements},
                       {"refineSteps", s.refineSteps},
                       {"refineStats", hud::statsJson(s.refineStats)},
                       {"prefetchStats", hud::statsJson(s.prefetchStats)},
                       {"bytesCached", s.cache.bytesCached},
                       {"evictions", s.cache.evictions}});
    return s;
}

Viewer::Viewer(store::VolumeStore& store, const node::RenderRequest& request,
               ViewerOptions options) {
    checkOptions(request, options);
    mLocal = std::make_unique<Local>(store, request);
    mImpl = std::make_unique<Impl>(*mLocal->transport, mLocal->info, store.manifest(), request,
                                   std::move(options));
}

Viewer::Viewer(node::FrameTransport& transport, const node::NodesInfo& info,
               const store::Manifest& manifest, const node::RenderRequest& request,
               ViewerOptions options)
    : mImpl(std::make_unique<Impl>(transport, info, manifest, request, std::move(options))) {}

Viewer::~Viewer() {
    mImpl.reset();  // the window first, then the local node
    mLocal.reset();
}

ViewerSummary Viewer::run() {
    return mImpl->run();
}

}  // namespace voxwall::viewer
