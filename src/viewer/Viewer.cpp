// Viewer.cpp — the frame loop: input, interaction state, refinement switches, tile renders,
// composition, HUD.
#include "voxwall/viewer/Viewer.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/cluster/TileLoader.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/BitmapText.h"
#include "voxwall/render/FallbackTexture.h"
#include "voxwall/render/Framebuffer.h"
#include "voxwall/render/GlfwWindow.h"
#include "voxwall/render/ImagePresenter.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/VolumeRenderer.h"
#include "voxwall/render/WallMosaic.h"
#include "voxwall/render/WallRenderer.h"
#include "Hud.h"
#include "voxwall/viewer/EventLog.h"
#include "voxwall/viewer/InputScript.h"
#include "voxwall/viewer/Interaction.h"
#include "voxwall/viewer/RefinementClock.h"

namespace voxwall::viewer {

using cluster::LevelBatch;
using cluster::TileLoader;
using cluster::TileRequest;
using cluster::add;

namespace {

constexpr double kIdleFrameMs = 1000.0 / 60;  // present at most this often when nothing changes
using hud::kDim;
using hud::kLoading;
using hud::kText;
using hud::megabytes;
using hud::statsJson;

}  // namespace

struct Viewer::Impl {
    struct TileSlot {
        int col = 0, row = 0;
        int x = 0, y = 0, w = 1, h = 1;  ///< rectangle in the wall area (window pixels)
        std::optional<render::VolumeTexture> texture;
        int level = -1;       ///< level of texture (-1: none)
        bool hasData = true;  ///< the last plan gave this tile a box
        std::unique_ptr<render::Framebuffer> fb;
    };

    store::VolumeStore& store;
    const store::Manifest& manifest;
    ViewerOptions o;
    EventLog log;
    std::unique_ptr<render::GlfwWindow> window;
    std::unique_ptr<render::ImagePresenter> presenter;
    std::unique_ptr<render::VolumeRenderer> renderer;
    std::unique_ptr<render::FallbackTexture> fallback;
    std::unique_ptr<render::WallMosaic> mosaic;
    std::unique_ptr<TileLoader> loader;
    std::optional<InputScript> script;
    Interaction in;
    RefinementClock clock;
    glm::dvec3 extent{1.0};
    std::vector<TileSlot> slots;
    std::vector<size_t> requestSlot;  ///< loader request index -> slot
    double factor = 1;  ///< window pixels per wall pixel
    int wallW = 1, wallH = 1, stripH = 0, textScale = 1;

    bool renderDirty = true, composeDirty = true;

    // Measurements.
    ViewerSummary summary;
    double fallbackMsSum = 0;
    double lastRenderMs = 0;
    std::deque<double> presentTimes;
    double releaseMs = 0;
    store::ReadStats refinementStats, totalPrefetch;
    render::Image composed;

    Impl(store::VolumeStore& s, ViewerOptions opts)
        : store(s),
          manifest(s.manifest()),
          o(std::move(opts)),
          in(o.view, o.params, o.tf, o.settleMs, o.hud, o.levelOverlay),
          clock(o.refineMs) {}

    // --- setup ---------------------------------------------------------------------------
    void setup();
    void loadFallback(uint64_t budget);
    void calibrateFallback();

    // --- per frame -----------------------------------------------------------------------
    void handle(const InputEvent& e, double now);
    void beginInteraction();
    void startRefinement(double now);
    void applyBatch(LevelBatch& b, double now);
    bool showingFallback() const {
        return in.interacting || !clock.active() || clock.showingFallback();
    }
    double renderWall();
    void compose();
    void drawHud(render::Image& img);
    render::Image wallPicture() const {
        return in.levelOverlay ? mosaic->levelsImage(manifest.levels) : mosaic->wallImage();
    }
    void saveScreenshot(const std::filesystem::path& file, bool wholeWindow = false);
    InputScript::Status status() const;
    double fps() const;
};

// --- setup -------------------------------------------------------------------------------

void Viewer::Impl::setup() {
    // Bad scripts and log paths fail before a window opens.
    if (!o.script.empty()) script = InputScript::load(o.script);
    log.open(o.log);
    const auto canvas = o.wall.canvasPx();
    factor = std::min(1.0, double(o.windowWidth) / canvas[0]);
    wallW = std::max(1, int(std::lround(canvas[0] * factor)));
    wallH = std::max(1, int(std::lround(canvas[1] * factor)));
    // The same strip WallMosaic::levelsImage adds for its legend, so both pictures fit.
    const int legendScale = std::max(1, wallW / 600);
    stripH = (render::bitmapTextHeight() + 6) * legendScale * 2;
    textScale = wallW >= 1200 ? 2 : 1;

    window = std::make_unique<render::GlfwWindow>(wallW, wallH + stripH,
                                                  fmt::format("voxwall view: {}", o.wall.name));
    summary.gl = window->description();
    presenter = std::make_unique<render::ImagePresenter>();
    renderer = std::make_unique<render::VolumeRenderer>(render::volumeInfo(manifest));
    renderer->setTransferFunction(render::TransferFunction::resolve(in.tfName()));
    renderer->setEmptySpaceMap(
        std::make_shared<render::EmptySpaceMap>(render::EmptySpaceMap::fromManifest(manifest)));
    mosaic = std::make_unique<render::WallMosaic>(o.wall, factor, 1 << 30);
    extent = view::volumeExtent(manifest);
    for (const auto& t : o.wall.tiles) {
        TileSlot s;
        s.col = t.col;
        s.row = t.row;
        const auto px = o.wall.tileRectPx(t);
        // Round the edges as WallMosaic does, so each render lands on its rectangle unscaled.
        s.x = int(std::lround(px.x * factor));
        s.y = int(std::lround(px.y * factor));
        s.w = std::max(1, int(std::lround(px.right() * factor)) - s.x);
        s.h = std::max(1, int(std::lround(px.bottom() * factor)) - s.y);
        slots.push_back(std::move(s));
    }

    log.write("start", {{"wall", o.wall.name},
                        {"tiles", slots.size()},
                        {"window", {wallW, wallH + stripH}},
                        {"factor", factor},
                        {"gl", summary.gl},
                        {"levels", manifest.levels},
                        {"cacheBytes", o.cacheBytes},
                        {"refineMs", o.refineMs}});
    spdlog::info("view: {} wall ({} tiles) in a {}x{} window ({:.3f} of its pixels), {}",
                 o.wall.name, slots.size(), wallW, wallH + stripH, factor, summary.gl);
    calibrateFallback();
    // The cache is set after the fallback is read: its bricks are resident on the GPU already.
    if (o.cacheBytes > 0) store.setCache(std::make_shared<store::BrickCache>(o.cacheBytes));
    loader = std::make_unique<TileLoader>(store, o.prefetch);
    in.attach(*window, double(wallH) / (wallH + stripH));
}

void Viewer::Impl::loadFallback(uint64_t budget) {
    fallback.reset();
    fallback = std::make_unique<render::FallbackTexture>(store, budget);
    for (const auto& w : fallback->warnings()) spdlog::warn("fallback texture: {}", w);
    summary.fallbackLevel = fallback->level();
}

void Viewer::Impl::calibrateFallback() {
    uint64_t budget = o.fallbackBudget;
    for (;;) {
        loadFallback(budget);
        renderWall();  // warms shaders and the driver
        const double ms = renderWall();
        const int level = fallback->level();
        const bool ok = ms <= 1000.0 / o.minFps;
        log.write("fallback", {{"level", level},
                               {"dims",
                                {fallback->texture().dims().x, fallback->texture().dims().y,
                                 fallback->texture().dims().z}},
                               {"loadMs", fallback->times().loadMs},
                               {"frameMs", ms},
                               {"minFps", o.minFps},
                               {"accepted", ok || level >= manifest.levels}});
        spdlog::info(
            "fallback texture: level {}, {} voxels, loaded in {:.0f} ms; a wall frame takes {:.1f} "
            "ms{}",
            level, toString(fallback->texture().dims()), fallback->times().loadMs, ms,
            ok ? "" : fmt::format(" (over 1/{} s)", o.minFps));
        if (ok || level >= manifest.levels) break;
        // Coarser until the interaction frame rate holds (paper 5.2: chosen for a minimum rate).
        budget = uint64_t(manifest.levelDims(level + 1).product());
    }
}

// --- input ---------------------------------------------------------------------------------

void Viewer::Impl::beginInteraction() {
    loader->cancel();
    clock.stop();
    // The old view's textures are of no use now; the fallback draws every tile.
    for (auto& s : slots) {
        s.texture.reset();
        s.level = -1;
    }
    log.write("interaction", {{"frame", summary.frames}});
}

void Viewer::Impl::handle(const InputEvent& e, double now) {
    const auto c = in.apply(e, now, double(wallW) / wallH, summary.frames);
    if (c.began) beginInteraction();
    if (c.view || c.params) renderDirty = true;
    if (c.tf) {
        renderer->setTransferFunction(render::TransferFunction::resolve(in.tfName()));
        renderDirty = true;
    }
    if (c.display) composeDirty = true;
    if (c.key) log.write("key", in.keyState(e.key));
}

// --- refinement ----------------------------------------------------------------------------

void Viewer::Impl::startRefinement(double now) {
    in.refining();
    releaseMs = now;
    refinementStats = {};
    ++summary.refinements;
    const auto t0 = std::chrono::steady_clock::now();
    const view::WallPlan plan = view::planWall(manifest, o.wall, in.view, o.plan);
    const double clipMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::vector<TileRequest> requests;
    requestSlot.clear();
    int finest = manifest.levels;
    nlohmann::json budgetLevels = nlohmann::json::array();
    for (const auto& tp : plan.tiles) {
        const auto it = std::find_if(slots.begin(), slots.end(), [&](const TileSlot& s) {
            return s.col == tp.col && s.row == tp.row;
        });
        VOXWALL_CHECK(it != slots.end());
        it->hasData = tp.box.has_value();
        budgetLevels.push_back(tp.level ? nlohmann::json(*tp.level) : nlohmann::json(nullptr));
        if (!tp.box) continue;
        requests.push_back({tp.col, tp.row, *tp.box, *tp.level});
        requestSlot.push_back(size_t(it - slots.begin()));
        finest = std::min(finest, *tp.level);
    }
    const int start = RefinementClock::startLevel(fallback->level(), finest);
    clock.start(start, finest, now);
    log.write("refine-start", {{"refinement", summary.refinements},
                               {"frame", summary.frames},
                               {"startLevel", start},
                               {"finest", finest},
                               {"budgetLevels", budgetLevels},
                               {"tilesWithData", requests.size()},
                               {"clipMs", clipMs},
                               {"view", in.view.toJson()}});
    spdlog::info("released: refining {} tiles from level {} to {} (clipping took {:.1f} ms)",
                 requests.size(), start, finest, clipMs);
    if (requests.empty()) {
        clock.start(0, 0, now);
        clock.switched(now);  // nothing to load: the wall shows no data
    } else {
        loader->start(std::move(requests), start);
    }
    renderDirty = true;
}

void Viewer::Impl::applyBatch(LevelBatch& b, double now) {
    std::vector<std::string> warnings;
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t i = 0; i < b.tiles.size(); ++i) {
        TileSlot& s = slots[requestSlot[i]];
        if (b.tiles[i]) {
            s.texture.reset();  // free the old one first: GPU memory holds one per tile
            s.texture.emplace(
                render::uploadOrCoarser(std::move(*b.tiles[i]), manifest.dims, warnings));
            s.level = s.texture->level();
        }
    }
    for (const auto& w : b.warnings) spdlog::warn("{}", w);
    for (const auto& w : warnings) spdlog::warn("{}", w);
    const double uploadMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    clock.switched(now);
    ++summary.refineSteps;
    add(summary.refineStats, b.stats);
    add(refinementStats, b.stats);
    log.write("refine", {{"refinement", summary.refinements},
                         {"frame", summary.frames},
                         {"level", b.level},
                         {"tileLevels", b.tileLevels},
                         {"fromCache", b.fromCache},
                         {"progressive", b.progressive},
                         {"stats", statsJson(b.stats)},
                         {"warnings", b.warnings},
                         {"loadMs", b.loadMs},
                         {"uploadMs", uploadMs},
                         {"sinceReleaseMs", now - releaseMs}});
    spdlog::info(
        "refine: level {} ({} tiles progressive, {} from cache): cache hits {}, misses {}, read {} "
        "in {} bricks; "
        "load {:.1f} ms, upload {:.1f} ms",
        b.level, b.progressive, b.fromCache, b.stats.cacheHits, b.stats.cacheMisses,
        megabytes(b.stats.bytesRead), b.stats.bricksRead, b.loadMs, uploadMs);
    if (clock.done()) {
        log.write("refined", {{"refinement", summary.refinements},
                              {"level", b.level},
                              {"stats", statsJson(refinementStats)},
                              {"sinceReleaseMs", now - releaseMs}});
        spdlog::info("refined in {:.0f} ms: read {} ({} cache hits, {} misses)", now - releaseMs,
                     megabytes(refinementStats.bytesRead), refinementStats.cacheHits,
                     refinementStats.cacheMisses);
    }
    renderDirty = true;
}

// --- drawing -------------------------------------------------------------------------------

double Viewer::Impl::renderWall() {
    const auto t0 = std::chrono::steady_clock::now();
    const bool fb = !loader || showingFallback();
    for (auto& s : slots) {
        if (!s.fb || s.fb->width() != s.w || s.fb->height() != s.h)
            s.fb = std::make_unique<render::Framebuffer>(s.w, s.h);
        s.fb->clear();
        const render::VolumeTexture* tex =
            fb ? &fallback->texture() : (s.hasData && s.texture ? &*s.texture : nullptr);
        std::optional<int> level;
        if (tex) {
            const auto tv = view::tileView(o.wall, in.view, extent, s.col, s.row);
            renderer->render(*tex, tv.objectToClip, in.params, *s.fb);
            level = tex->level();
        }
        mosaic->place(s.col, s.row, s.fb->read().toImage(in.params.background), level);
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    lastRenderMs = ms;
    composeDirty = true;
    return ms;
}

double Viewer::Impl::fps() const {
    if (presentTimes.size() < 2) return 0;
    return 1000.0 * double(presentTimes.size() - 1) /
           std::max(1e-3, presentTimes.back() - presentTimes.front());
}

void Viewer::Impl::drawHud(render::Image& img) {
    const int sc = textScale;
    std::vector<std::string> lines;
    const auto cache = store.cache() ? store.cache()->stats() : store::CacheStats{};
    if (in.interacting)
        lines.push_back(fmt::format("FALLBACK L{}  MOVING", fallback->level()));
    else if (clock.done())
        lines.push_back(
            fmt::format("LEVEL {}  DONE{}", clock.shownLevel(),
                        loader->state() == TileLoader::State::Prefetching ? "  PREFETCHING" : ""));
    else if (clock.active())
        lines.push_back(
            clock.showingFallback()
                ? fmt::format("FALLBACK L{}  LOADING L{}", fallback->level(), clock.nextLevel())
                : fmt::format("LEVEL {}  LOADING L{}", clock.shownLevel(), clock.nextLevel()));
    else
        lines.push_back(fmt::format("FALLBACK L{}", fallback->level()));
    lines.push_back(fmt::format("FPS {:.1f}  FRAME {:.1f} MS", fps(), lastRenderMs));
    lines.push_back(hud::upper(fmt::format("{}  {}  TF {}", render::methodName(in.params.method),
                                      render::modeName(in.params.mode), in.tfName())));
    lines.push_back(fmt::format("CACHE HITS {}  MISSES {}  READ {}", summary.refineStats.cacheHits,
                                summary.refineStats.cacheMisses,
                                megabytes(summary.refineStats.bytesRead)));
    lines.push_back(fmt::format("CACHE {} / {}  PREFETCH {}", megabytes(cache.bytesCached),
                                megabytes(o.cacheBytes), megabytes(totalPrefetch.bytesRead)));
    // Per tile: its level and whether it is still loading.
    const int next = clock.nextLevel();
    for (const auto& s : slots) {
        if (in.levelOverlay) break;  // the overlay labels every tile already
        std::string label;
        bool loading = false;
        if (in.interacting || !clock.active() || clock.showingFallback()) {
            label = "FALLBACK";
            loading = !in.interacting && clock.active();
        } else if (!s.hasData) {
            label = "NO DATA";
        } else {
            label = fmt::format("L{}", s.level);
            for (size_t i = 0; i < requestSlot.size(); ++i)
                if (&slots[requestSlot[i]] == &s && next >= 0 && s.level > next) loading = true;
        }
        // Loading: the level being loaded in brackets, dropped where the tile is too narrow.
        if (loading) {
            const std::string full = fmt::format("{} (L{})", label, next);
            if (render::bitmapTextWidth(full, sc) + 6 * sc <= s.w) label = full;
        }
        hud::tileLabel(img, s.x, s.y, label,
                       loading ? kLoading : s.hasData || in.interacting ? kText : kDim, sc);
    }
    hud::box(img, lines, sc);
}

void Viewer::Impl::compose() {
    render::Image img = hud::window(wallPicture(), wallH, stripH, !in.levelOverlay);
    if (in.hud) drawHud(img);
    composed = std::move(img);
    composeDirty = false;
}

void Viewer::Impl::saveScreenshot(const std::filesystem::path& file, bool wholeWindow) {
    render::writePng(file, wholeWindow ? composed : wallPicture());
    log.write("screenshot", {{"file", file.string()},
                             {"frame", summary.frames},
                             {"fallback", showingFallback()},
                             {"window", wholeWindow}});
    spdlog::info("screenshot: {}", file.string());
}

InputScript::Status Viewer::Impl::status() const {
    InputScript::Status st;
    st.refined = !in.interacting && !in.dragging && clock.done();
    st.idle = st.refined && loader->state() == TileLoader::State::Idle;
    return st;
}

// --- the loop ------------------------------------------------------------------------------

Viewer::Viewer(store::VolumeStore& store, ViewerOptions options)
    : mImpl(std::make_unique<Impl>(store, std::move(options))) {
    if (!(mImpl->o.minFps > 0)) throw ValueError("--min-fps must be positive");
    if (!(mImpl->o.refineMs >= 0)) throw ValueError("--refine-ms must be >= 0");
    if (mImpl->o.windowWidth < 16) throw ValueError("--window-width must be at least 16");
    mImpl->setup();
}

Viewer::~Viewer() = default;

ViewerSummary Viewer::run() {
    Impl& m = *mImpl;
    // The start-up view counts as a finished interaction: refine it at once.
    m.in.startSettled();
    while (!m.in.quit && !m.window->shouldClose()) {
        const double frameStart = m.log.nowMs();
        m.window->pollEvents();
        std::vector<InputEvent> events = m.in.takePending();
        if (m.script) {
            auto scripted = m.script->poll(frameStart / 1000.0, m.status());
            events.insert(events.end(), scripted.begin(), scripted.end());
        }
        for (const auto& e : events) m.handle(e, frameStart);

        if (m.in.settled(frameStart)) m.startRefinement(frameStart);
        if (!m.in.interacting && m.clock.due(frameStart)) {
            if (auto batch = m.loader->take()) {
                VOXWALL_CHECK(batch->level == m.clock.nextLevel());
                m.applyBatch(*batch, frameStart);
            }
        }
        if (auto r = m.loader->takePrefetchReport()) {
            add(m.summary.prefetchStats, r->stats);
            add(m.totalPrefetch, r->stats);
            const auto cs = m.store.cache()->stats();
            m.log.write("prefetch", {{"refinement", m.summary.refinements},
                                     {"boxes", r->boxes},
                                     {"cacheFull", r->cacheFull},
                                     {"cancelled", r->cancelled},
                                     {"stats", statsJson(r->stats)},
                                     {"ms", r->ms},
                                     {"bytesCached", cs.bytesCached},
                                     {"evictions", cs.evictions}});
            spdlog::info("prefetch: {} boxes, read {} in {} bricks, {:.0f} ms; cache holds {}{}",
                         r->boxes, megabytes(r->stats.bytesRead), r->stats.bricksRead, r->ms,
                         megabytes(cs.bytesCached), r->cacheFull ? " (full: stopped)" : "");
            m.composeDirty = true;
        }
        m.loader->rethrow();

        if (m.renderDirty) {
            const bool fb = m.showingFallback();
            const double ms = m.renderWall();
            m.renderDirty = false;
            ++m.summary.renderedFrames;
            if (fb) {
                ++m.summary.fallbackFrames;
                m.fallbackMsSum += ms;
                m.summary.maxFallbackMs = std::max(m.summary.maxFallbackMs, ms);
            }
            m.log.write("frame", {{"frame", m.summary.frames},
                                  {"shown", fb ? "fallback" : "tiles"},
                                  {"level", fb ? m.fallback->level() : m.clock.shownLevel()},
                                  {"dragging", m.in.dragging},
                                  {"interacting", m.in.interacting},
                                  {"ms", ms}});
        }
        // The HUD's fps and loading state change without a new render.
        if (m.in.hud) m.composeDirty = true;
        if (m.composeDirty) m.compose();
        for (const auto& [f, whole] : m.in.screenshots) m.saveScreenshot(f, whole);
        m.in.screenshots.clear();
        const auto fbSize = m.window->framebufferSize();
        m.presenter->present(m.composed, fbSize[0], fbSize[1]);
        m.window->swapBuffers();
        ++m.summary.frames;
        m.presentTimes.push_back(m.log.nowMs());
        while (m.presentTimes.size() > 2 && m.presentTimes.back() - m.presentTimes.front() > 1000)
            m.presentTimes.pop_front();
        if (m.o.frames > 0 && m.summary.frames >= m.o.frames) break;
        // Nothing moving and nothing to draw: do not spin the (shared) CPU.
        const double spent = m.log.nowMs() - frameStart;
        if (!m.in.dragging && spent < kIdleFrameMs)
            std::this_thread::sleep_for(
                std::chrono::duration<double, std::milli>(kIdleFrameMs - spent));
    }
    m.loader->cancel();
    if (!m.o.screenshot.empty()) m.saveScreenshot(m.o.screenshot);
    m.summary.meanFallbackMs =
        m.summary.fallbackFrames ? m.fallbackMsSum / m.summary.fallbackFrames : 0;
    if (m.store.cache()) m.summary.cache = m.store.cache()->stats();
    const auto& s = m.summary;
    m.log.write("exit", {{"frames", s.frames},
                         {"renderedFrames", s.renderedFrames},
                         {"fallbackFrames", s.fallbackFrames},
                         {"maxFallbackMs", s.maxFallbackMs},
                         {"meanFallbackMs", s.meanFallbackMs},
                         {"refinements", s.refinements},
                         {"refineSteps", s.refineSteps},
                         {"refineStats", statsJson(s.refineStats)},
                         {"prefetchStats", statsJson(s.prefetchStats)},
                         {"bytesCached", s.cache.bytesCached},
                         {"evictions", s.cache.evictions}});
    return s;
}

}  // namespace voxwall::viewer
