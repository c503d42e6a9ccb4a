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
#include "voxwall/viewer/EventLog.h"
#include "voxwall/viewer/InputScript.h"
#include "voxwall/viewer/RefinementClock.h"
#include "voxwall/viewer/Trackball.h"

namespace voxwall::viewer {

using cluster::LevelBatch;
using cluster::TileLoader;
using cluster::TileRequest;
using cluster::add;

namespace {

constexpr render::Rgba8 kText{235, 235, 235, 255};
constexpr render::Rgba8 kDim{150, 150, 160, 255};
constexpr render::Rgba8 kLoading{250, 200, 60, 255};
constexpr double kIdleFrameMs = 1000.0 / 60;  // present at most this often when nothing changes

std::string upper(std::string s) {
    for (auto& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
    return s;
}

std::string megabytes(uint64_t bytes) {
    if (bytes < 1024 * 1024) return fmt::format("{:.1f} KB", double(bytes) / 1024.0);
    return fmt::format("{:.2f} MB", double(bytes) / (1024.0 * 1024.0));
}

/// Darkens a rectangle so that HUD text stays readable over a bright volume.
void shade(render::Image& img, int x, int y, int w, int h) {
    for (int j = std::max(0, y); j < std::min(img.height, y + h); ++j)
        for (int i = std::max(0, x); i < std::min(img.width, x + w); ++i) {
            uint8_t* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = uint8_t(p[c] * 2 / 7);
        }
}

nlohmann::json statsJson(const store::ReadStats& s) {
    return {{"bytesRead", s.bytesRead},
            {"bricksRead", s.bricksRead},
            {"bricksEmpty", s.bricksEmpty},
            {"cacheHits", s.cacheHits},
            {"cacheMisses", s.cacheMisses}};
}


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
    RefinementClock clock;
    Trackball trackball;
    view::ViewParams initialView;
    glm::dvec3 extent{1.0};
    std::vector<TileSlot> slots;
    std::vector<size_t> requestSlot;  ///< loader request index -> slot
    std::vector<std::string> tfNames;
    size_t tfIndex = 0;
    double factor = 1;  ///< window pixels per wall pixel
    int wallW = 1, wallH = 1, stripH = 0, textScale = 1;

    // Interaction.
    std::deque<InputEvent> pending;  ///< from GLFW callbacks
    bool dragging = false, movedInDrag = false, interacting = false, quit = false;
    InputEvent::Button dragButton = InputEvent::Button::Left;
    glm::dvec2 lastPos{0.5};
    double lastChangeMs = 0;
    bool renderDirty = true, composeDirty = true;
    std::vector<std::pair<std::string, bool>> screenshots;  ///< file, whole window (HUD)

    // Measurements.
    ViewerSummary summary;
    double fallbackMsSum = 0;
    double lastRenderMs = 0;
    std::deque<double> presentTimes;
    double releaseMs = 0;
    store::ReadStats refinementStats, totalPrefetch;
    render::Image composed;

    Impl(store::VolumeStore& s, ViewerOptions opts)
        : store(s), manifest(s.manifest()), o(std::move(opts)), clock(o.refineMs) {}

    // --- setup ---------------------------------------------------------------------------
    void setup();
    void loadFallback(uint64_t budget);
    void calibrateFallback();
    void installCallbacks();

    // --- per frame -----------------------------------------------------------------------
    void apply(const InputEvent& e, double now);
    void onKey(char key);
    void viewChanged(double now);
    void startRefinement(double now);
    void applyBatch(LevelBatch& b, double now);
    bool showingFallback() const {
        return interacting || !clock.active() || clock.showingFallback();
    }
    double renderWall();
    void compose();
    void drawHud(render::Image& img);
    render::Image wallPicture() const {
        return o.levelOverlay ? mosaic->levelsImage(manifest.levels) : mosaic->wallImage();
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
    tfNames = render::TransferFunction::presetNames();
    const auto it = std::find(tfNames.begin(), tfNames.end(), o.tf);
    if (it == tfNames.end()) {
        tfNames.insert(tfNames.begin(), o.tf);  // a file: first in the cycle
        tfIndex = 0;
    } else {
        tfIndex = size_t(it - tfNames.begin());
    }
    renderer->setTransferFunction(render::TransferFunction::resolve(tfNames[tfIndex]));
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
    initialView = o.view;
    trackball.reset(o.view.rotateDeg);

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
    installCallbacks();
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

void Viewer::Impl::installCallbacks() {
    GLFWwindow* w = window->handle();
    glfwSetWindowUserPointer(w, this);
    glfwSetCursorPosCallback(w, [](GLFWwindow* win, double x, double y) {
        auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(win));
        InputEvent e;
        e.kind = InputEvent::Kind::Move;
        int ww = 1, wh = 1;
        glfwGetWindowSize(win, &ww, &wh);
        const double wallFrac = double(self->wallH) / (self->wallH + self->stripH);
        e.pos = {x / std::max(1, ww), y / std::max(1.0, wh * wallFrac)};
        self->pending.push_back(e);
    });
    glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int button, int action, int) {
        auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(win));
        if (button != GLFW_MOUSE_BUTTON_LEFT && button != GLFW_MOUSE_BUTTON_RIGHT) return;
        double x = 0, y = 0;
        glfwGetCursorPos(win, &x, &y);
        int ww = 1, wh = 1;
        glfwGetWindowSize(win, &ww, &wh);
        const double wallFrac = double(self->wallH) / (self->wallH + self->stripH);
        InputEvent e;
        e.kind = action == GLFW_PRESS ? InputEvent::Kind::Press : InputEvent::Kind::Release;
        e.button =
            button == GLFW_MOUSE_BUTTON_LEFT ? InputEvent::Button::Left : InputEvent::Button::Right;
        e.pos = {x / std::max(1, ww), y / std::max(1.0, wh * wallFrac)};
        self->pending.push_back(e);
    });
    glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) {
        auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(win));
        InputEvent e;
        e.kind = InputEvent::Kind::Wheel;
        e.wheel = dy;
        self->pending.push_back(e);
    });
    glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int) {
        if (action != GLFW_PRESS) return;
        auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(win));
        InputEvent e;
        e.kind = InputEvent::Kind::Key;
        if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z)
            e.key = char('a' + (key - GLFW_KEY_A));
        else if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9)
            e.key = char('0' + (key - GLFW_KEY_0));
        else if (key == GLFW_KEY_ESCAPE)
            e.key = 'q';
        else
            return;
        self->pending.push_back(e);
    });
}

// --- input ---------------------------------------------------------------------------------

void Viewer::Impl::viewChanged(double now) {
    if (!interacting) {
        interacting = true;
        loader->cancel();
        clock.stop();
        // The old view's textures are of no use now; the fallback draws every tile.
        for (auto& s : slots) {
            s.texture.reset();
            s.level = -1;
        }
        log.write("interaction", {{"frame", summary.frames}});
    }
    lastChangeMs = now;
    renderDirty = true;
}

void Viewer::Impl::apply(const InputEvent& e, double now) {
    using K = InputEvent::Kind;
    const double aspect = double(wallW) / wallH;
    auto ball = [&](glm::dvec2 p) { return glm::dvec2((2 * p.x - 1) * aspect, 1 - 2 * p.y); };
    switch (e.kind) {
        case K::Press:
            dragging = true;
            movedInDrag = false;
            dragButton = e.button;
            lastPos = e.pos;
            break;
        case K::Move:
            if (dragging && e.pos != lastPos) {
                if (dragButton == InputEvent::Button::Left) {
                    trackball.drag(ball(lastPos), ball(e.pos));
                    o.view.rotateDeg = trackball.eulerDeg();
                } else {
                    // Pan in canvas widths / heights (y up): the window shows the whole canvas.
                    o.view.pan.x += e.pos.x - lastPos.x;
                    o.view.pan.y -= e.pos.y - lastPos.y;
                }
                lastPos = e.pos;
                movedInDrag = true;
                viewChanged(now);
            }
            break;
        case K::Release:
            if (dragging) {
                dragging = false;
                // Released: refine now rather than after the wheel's settle time.
                if (movedInDrag) lastChangeMs = now - o.settleMs;
            }
            break;
        case K::Wheel:
            if (e.wheel != 0) {
                o.view.zoom = std::clamp(o.view.zoom * std::pow(1.15, e.wheel), 1e-3, 1e3);
                viewChanged(now);
            }
            break;
        case K::Key:
            onKey(e.key);
            break;
        case K::Screenshot:
            screenshots.emplace_back(e.file, e.window);
            break;
        case K::Quit:
            quit = true;
            break;
    }
}

void Viewer::Impl::onKey(char key) {
    using render::Method;
    using render::Mode;
    switch (key) {
        case 't':
            tfIndex = (tfIndex + 1) % tfNames.size();
            renderer->setTransferFunction(render::TransferFunction::resolve(tfNames[tfIndex]));
            break;
        case 'm':
            o.params.method = o.params.method == Method::Slice ? Method::Raycast : Method::Slice;
            break;
        case 'o':
            o.params.mode = o.params.mode == Mode::Composite ? Mode::Mip
                            : o.params.mode == Mode::Mip     ? Mode::Iso
                                                             : Mode::Composite;
            break;
        case 'l':
            o.levelOverlay = !o.levelOverlay;
            composeDirty = true;
            break;
        case 'h':
            o.hud = !o.hud;
            composeDirty = true;
            break;
        case 's':
            screenshots.emplace_back(fmt::format("voxwall-view-{:04d}.png", summary.frames), false);
            break;
        case 'r':
            o.view = initialView;
            trackball.reset(initialView.rotateDeg);
            viewChanged(log.nowMs());
            lastChangeMs -= o.settleMs;  // a reset is a finished interaction
            break;
        case 'q':
            quit = true;
            break;
        default:
            return;
    }
    log.write("key", {{"key", std::string(1, key)},
                      {"tf", tfNames[tfIndex]},
                      {"method", render::methodName(o.params.method)},
                      {"mode", render::modeName(o.params.mode)},
                      {"overlay", o.levelOverlay},
                      {"hud", o.hud}});
    if (key == 't' || key == 'm' || key == 'o') renderDirty = true;
}

// --- refinement ----------------------------------------------------------------------------

void Viewer::Impl::startRefinement(double now) {
    interacting = false;
    releaseMs = now;
    refinementStats = {};
    ++summary.refinements;
    const auto t0 = std::chrono::steady_clock::now();
    const view::WallPlan plan = view::planWall(manifest, o.wall, o.view, o.plan);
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
                               {"view", o.view.toJson()}});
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
            const auto tv = view::tileView(o.wall, o.view, extent, s.col, s.row);
            renderer->render(*tex, tv.objectToClip, o.params, *s.fb);
            level = tex->level();
        }
        mosaic->place(s.col, s.row, s.fb->read().toImage(o.params.background), level);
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
    const int lh = (render::bitmapTextHeight() + 4) * sc;
    std::vector<std::string> lines;
    const auto cache = store.cache() ? store.cache()->stats() : store::CacheStats{};
    if (interacting)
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
    lines.push_back(upper(fmt::format("{}  {}  TF {}", render::methodName(o.params.method),
                                      render::modeName(o.params.mode), tfNames[tfIndex])));
    lines.push_back(fmt::format("CACHE HITS {}  MISSES {}  READ {}", summary.refineStats.cacheHits,
                                summary.refineStats.cacheMisses,
                                megabytes(summary.refineStats.bytesRead)));
    lines.push_back(fmt::format("CACHE {} / {}  PREFETCH {}", megabytes(cache.bytesCached),
                                megabytes(o.cacheBytes), megabytes(totalPrefetch.bytesRead)));
    // Per tile: its level and whether it is still loading.
    const int next = clock.nextLevel();
    for (const auto& s : slots) {
        if (o.levelOverlay) break;  // the overlay labels every tile already
        std::string label;
        bool loading = false;
        if (interacting || !clock.active() || clock.showingFallback()) {
            label = "FALLBACK";
            loading = !interacting && clock.active();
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
        const int tw = render::bitmapTextWidth(label, sc);
        shade(img, s.x, s.y, tw + 6 * sc, lh + 2 * sc);
        const render::Rgba8 colour = loading ? kLoading : s.hasData || interacting ? kText : kDim;
        render::drawBitmapText(img, s.x + 3 * sc, s.y + 3 * sc, label, colour, sc);
    }
    // The wall-wide box last, over the tile labels it covers.
    int w = 0;
    for (const auto& l : lines) w = std::max(w, render::bitmapTextWidth(l, sc));
    img.fillRect(0, 0, w + 8 * sc, int(lines.size()) * lh + 6 * sc, {16, 16, 20, 255});
    for (size_t i = 0; i < lines.size(); ++i)
        render::drawBitmapText(img, 4 * sc, 4 * sc + int(i) * lh, lines[i], kText, sc);
}

void Viewer::Impl::compose() {
    render::Image img(wallW, wallH + stripH, {0, 0, 0, 255});
    img.blit(wallPicture(), 0, 0);
    if (!o.levelOverlay) {
        const std::string help = "DRAG: ROTATE  RIGHT-DRAG: PAN  WHEEL: ZOOM  T M O L H S R Q";
        const int sc = std::max(1, wallW / 600);
        render::drawBitmapText(img, 4 * sc, wallH + (stripH - render::bitmapTextHeight(sc)) / 2,
                               help, kDim, sc);
    }
    if (o.hud) drawHud(img);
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
    st.refined = !interacting && !dragging && clock.done();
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
    m.interacting = true;
    m.lastChangeMs = -m.o.settleMs;
    while (!m.quit && !m.window->shouldClose()) {
        const double frameStart = m.log.nowMs();
        m.window->pollEvents();
        std::vector<InputEvent> events(m.pending.begin(), m.pending.end());
        m.pending.clear();
        if (m.script) {
            auto scripted = m.script->poll(frameStart / 1000.0, m.status());
            events.insert(events.end(), scripted.begin(), scripted.end());
        }
        for (const auto& e : events) m.apply(e, frameStart);

        if (m.interacting && !m.dragging && frameStart - m.lastChangeMs >= m.o.settleMs)
            m.startRefinement(frameStart);
        if (!m.interacting && m.clock.due(frameStart)) {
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
                                  {"dragging", m.dragging},
                                  {"interacting", m.interacting},
                                  {"ms", ms}});
        }
        // The HUD's fps and loading state change without a new render.
        if (m.o.hud) m.composeDirty = true;
        if (m.composeDirty) m.compose();
        for (const auto& [f, whole] : m.screenshots) m.saveScreenshot(f, whole);
        m.screenshots.clear();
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
        if (!m.dragging && spent < kIdleFrameMs)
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
