// NodeRenderer.cpp — a node's frame: plan on a new still view, show fallback or loaded levels.
#include "voxwall/node/NodeRenderer.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/LevelVolumes.h"
#include "voxwall/node/TileBackends.h"
#include "voxwall/node/TileLoader.h"
#include "voxwall/render/TileBackend.h"

namespace voxwall::node {

void addNodeStats(NodeStats& a, const NodeStats& b) {
    a.refine += b.refine;
    a.prefetch += b.prefetch;
    a.cacheBytes += b.cacheBytes;
    a.cacheLimit += b.cacheLimit;
    a.evictions += b.evictions;
    a.refineSteps = std::max(a.refineSteps, b.refineSteps);
    a.loading = a.loading || b.loading;
    a.prefetching = a.prefetching || b.prefetching;
    a.cacheFull = a.cacheFull || b.cacheFull;
    a.fallbackLevel = std::max(a.fallbackLevel, b.fallbackLevel);
}

std::pair<int, int> mosaicTileSize(const wall::Wall& wall, double tileScale, int maxWidth, int col,
                                   int row) {
    // WallMosaic's rectangle: edges rounded, not sizes.
    const auto canvas = wall.canvasPx();
    const double f = tileScale * std::min(1.0, maxWidth / (canvas[0] * tileScale));
    const auto px = wall.tileRectPx(wall.tile(col, row));
    const int x0 = int(std::lround(px.x * f)), y0 = int(std::lround(px.y * f));
    const int x1 = int(std::lround(px.right() * f)), y1 = int(std::lround(px.bottom() * f));
    return {std::max(1, x1 - x0), std::max(1, y1 - y0)};
}

namespace {

/// What a frame's pictures depend on besides the loads: the same key (and nothing loaded or
/// changed since) draws the same pictures.
struct FrameKey {
    view::ViewParams view;
    bool interacting = false, waitForLoads = false;
    int targetLevel = 0;
    std::optional<uint64_t> fallbackBudget;
    render::Method method{};
    render::Mode mode{};
    bool operator==(const FrameKey&) const = default;
};

/// The node's BrickCache (null: none), the loader's alone: the fallback (and the viewer's coarser
/// ones while it calibrates) are resident in the backend, their bricks need no RAM copy.
std::shared_ptr<store::BrickCache> loaderCache(const NodeConfig& config) {
    if (config.cacheBytes == 0) return nullptr;
    return std::make_shared<store::BrickCache>(config.cacheBytes);
}

}  // namespace

struct NodeRenderer::Impl {
    struct Tile {
        size_t index = 0;
        int col = 0, row = 0;
        view::TileView view;
        std::optional<Box3i> planBox;
        std::optional<int> budgetLevel;
        std::unique_ptr<render::TileVolume> texture;
        Box3i textureBox0;
        double loadMs = 0, uploadMs = 0;  ///< of the batch that last changed the texture
        double clipMs = 0;                ///< of the plan, until a frame reports it
        std::vector<std::string> warnings;
        bool fresh = false;  ///< changed since the last frame (its times go into that frame)
    };

    Impl(store::VolumeStore& s, render::Renderer renderer, render::GlPlatform platform,
         bool windows)
        : store(s),
          backend(makeTileBackend(renderer, volumeInfo(s.manifest()), platform, windows)) {}

    store::VolumeStore& store;
    std::unique_ptr<render::TileBackend> backend;  // destroyed after everything it holds
    std::unique_ptr<FallbackVolume> fallback;
    std::unique_ptr<TileLoader> loader;
    std::vector<Tile> tiles;
    render::RenderParams params;
    std::optional<view::ViewParams> plannedView;  ///< the still view the tiles are planned for
    int fallbackLevel = 0;
    // The loads of the planned view: request i is tiles[requestTile[i]]; batches come for
    // levels startLevel, startLevel-1, ..., loadFinest; appliedLevel is the last one uploaded
    // (INT_MAX: none), pending the next one, taken from the loader but not shown yet.
    std::vector<size_t> requestTile;
    int loadFinest = INT_MAX, appliedLevel = INT_MAX;
    std::optional<LevelBatch> pending;
    NodeStats stats;
    // The last frame, reused while the state does not change (a wall at rest).
    std::optional<FrameKey> lastKey;
    std::vector<TileFrame> lastFrame;

    void dropPlan() {
        loader->cancel();
        plannedView.reset();
        requestTile.clear();
        pending.reset();
        loadFinest = appliedLevel = INT_MAX;
        for (auto& t : tiles) {
            t.texture.reset();  // the old view's boxes: free the texture memory for the new ones
            t.planBox.reset();
            t.budgetLevel.reset();
        }
    }

    /// The level the loads have (or will have) for target `level`.
    int loadLevel(int level) const { return std::max(level, loadFinest); }

    void poll() {
        if (!pending && !requestTile.empty() && appliedLevel > loadFinest) pending = loader->take();
        if (auto r = loader->takePrefetchReport()) {
            stats.prefetch += r->stats;
            stats.cacheFull = r->cacheFull;
        }
    }

    /// Uploads batches until the textures are at loadLevel(level), waiting for loads if needed.
    void applyUpTo(int level) {
        const int want = loadLevel(level);
        while (!requestTile.empty() && appliedLevel > want) {
            LevelBatch b = pending ? std::move(*pending) : loader->wait();
            pending.reset();
            for (size_t i = 0; i < b.tiles.size(); ++i) {
                if (!b.tiles[i]) continue;
                Tile& t = tiles[requestTile[i]];
                store::LevelVolume v = std::move(*b.tiles[i]);
                const int64_t scaleK = int64_t{1} << v.level;
                t.textureBox0 =
                    intersect({v.box.lo * scaleK, v.box.hi * scaleK}, store.manifest().volumeBox());
                t.warnings = b.tileWarnings[i];
                t.texture.reset();
                t.texture = backend->upload(levelData(std::move(v)), &t.uploadMs);
                t.loadMs = b.tileMs[i];
                t.fresh = true;
            }
            stats.refine += b.stats;
            ++stats.refineSteps;
            appliedLevel = b.level;
        }
    }

    /// The resident fallback for the job's budgets, drawn while the view moves.
    void loadFallback(const Job& o) {
        fallback.reset();
        fallback =
            std::make_unique<FallbackVolume>(store, *backend, o.fallbackBudget, o.textureBytes);
        fallbackLevel = fallback->level();
        spdlog::info(
            "fallback texture: level {}, {} voxels, {:.0f} ms to load, {:.0f} ms to upload",
            fallbackLevel, toString(fallback->volume().dims()), fallback->times().loadMs,
            fallback->times().uploadMs);
        for (const auto& w : fallback->warnings()) spdlog::warn("fallback texture: {}", w);
    }

    /// The frame's TF, method, mode and fallback budget; true if the pictures change.
    bool applySettings(const FrameState& state, Job& job) {
        bool changed = false;
        if (state.tf) {
            backend->setTransferFunction(*state.tf);
            changed = true;
        }
        if (state.method) params.method = *state.method;
        if (state.mode) params.mode = *state.mode;
        if (state.fallbackBudget && *state.fallbackBudget != job.fallbackBudget) {
            dropPlan();  // which tiles load depends on the fallback's level
            job.fallbackBudget = *state.fallbackBudget;
            loadFallback(job);
            changed = true;
        }
        if (state.channels && *state.channels != job.channels) {
            const bool shown = state.channels->visible != job.channels.visible ||
                               state.channels->blend != job.channels.blend;
            job.channels = *state.channels;
            setChannels(*backend, shownAs(backend->channels(), job.channels), store.dir());
            changed = changed || shown;
        }
        return changed;
    }

    /// Moving: no clipping, no loads (the paper's point: clipping is too slow for interactive
    /// rates); every tile draws the resident fallback, seen through its frustum of the view.
    void followView(const FrameState& state, const Job& job) {
        if (plannedView) dropPlan();
        const glm::dvec3 extent = view::volumeExtent(store.manifest());
        for (auto& t : tiles) t.view = view::tileView(job.wall, state.view, extent, t.col, t.row);
    }

    /// A new still view: plan the tiles (box and budget level each) and start their loads.
    /// Returns true (the pictures change).
    bool planStillView(const FrameState& state, const Job& job) {
        dropPlan();
        const Stopwatch planning;
        // Only this node's tiles: a sharded store's shards that no tile of it shows stay unread.
        view::PlanOptions options = job.plan;
        for (const auto& t : tiles) options.onlyTiles.push_back(t.index);
        const auto plan = view::planWall(store.index(), job.wall, state.view, options);
        const double clipMs = planning.ms() / double(std::max<size_t>(plan.tiles.size(), 1));
        std::vector<TileRequest> requests;
        for (size_t s = 0; s < tiles.size(); ++s) {
            auto& t = tiles[s];
            const auto& tp = plan.tiles[t.index];
            t.view = tp.view;
            t.planBox = tp.box;
            t.budgetLevel = tp.level;
            t.clipMs = clipMs;
            if (!tp.box) continue;
            // A tile whose budget level is the fallback's or coarser shows the fallback.
            if (!state.waitForLoads && *tp.level >= fallbackLevel) continue;
            requests.push_back({t.col, t.row, *tp.box, *tp.level});
            requestTile.push_back(s);
            loadFinest = std::min(loadFinest, *tp.level);
        }
        if (!requests.empty()) {
            // Progressive: start one level below the fallback (the fallback shows that level
            // already); a plain render loads every tile's final level at once.
            const int start =
                state.waitForLoads ? loadFinest : std::max(loadFinest, fallbackLevel - 1);
            loader->start(std::move(requests), start);
        }
        plannedView = state.view;
        return true;
    }

    /// One tile's picture: its loaded level, or the fallback, or nothing (no data in view).
    TileFrame drawTile(Tile& t, const FrameState& state, bool fallbackFrame, const Job& job,
                       const NodeConfig& config) {
        const bool interacting = state.interacting;
        TileFrame f;
        f.col = t.col;
        f.row = t.row;
        f.clipMs = std::exchange(t.clipMs, 0.0);
        const double scale = job.scale;
        const int w = std::max(1, int(std::lround(t.view.widthPx * scale)));
        const int h = std::max(1, int(std::lround(t.view.heightPx * scale)));
        backend->begin(w, h);
        const render::TileVolume* vol = nullptr;
        if (interacting || t.planBox) {
            if (fallbackFrame || !t.texture) {
                vol = &fallback->volume();
                f.fallback = true;
            } else {
                vol = t.texture.get();
                f.box = t.textureBox0;
                if (t.fresh) {
                    f.loadMs = t.loadMs;
                    f.uploadMs = t.uploadMs;
                    f.warnings = t.warnings;
                    t.fresh = false;
                }
            }
            f.level = vol->level();
            f.finest = *f.level <= t.budgetLevel.value_or(0);
            f.voxels = vol->dims().product();
        }
        // Jittered rays are keyed by the pixel's place on the wall canvas (y up, at this scale),
        // so that neighbouring tiles continue one pattern.
        render::RenderParams p = params;
        const auto rect = job.wall.tileRectPx(job.wall.tiles[t.index]);
        p.jitterOrigin = {int(std::lround(rect.x * scale)),
                          int(std::lround((job.wall.canvasPx()[1] - rect.bottom()) * scale))};
        // A plain render may draw a tile several times (benchmarks): the fastest counts.
        const int draws = vol ? (state.waitForLoads ? std::max(job.repeat, 1) : 1) : 0;
        for (int i = 0; i < draws; ++i) {
            if (i > 0) backend->begin(w, h);
            const Stopwatch drawing;
            backend->draw(*vol, t.view.objectToClip, p);
            const double ms = drawing.ms();
            f.renderMs = i == 0 ? ms : std::min(f.renderMs, ms);
        }
        if (!config.readBack) {
            f.picture = backend->picture();  // read back by whoever needs its pixels
        } else {
            const Stopwatch reading;
            f.image = backend->read().toImage(params.background);
            f.readMs = reading.ms();
        }
        for (const auto& wmsg : f.warnings) spdlog::warn("tile ({},{}): {}", f.col, f.row, wmsg);
        return f;
    }
};

NodeRenderer::NodeRenderer(store::VolumeStore& store, const Job& job, NodeConfig config)
    : mImpl(
          std::make_unique<Impl>(store, config.renderer, config.platform, config.windows.enabled)),
      mJob(job),
      mConfig(std::move(config)) {
    auto& m = *mImpl;
    m.backend->setTransferFunction(mJob.tf);
    const auto& manifest = store.manifest();
    // The channels before the fallback loads: a backend that cannot draw them says so at once;
    // then the windows of a multichannel store from the fallback's samples.
    setChannels(*m.backend, channelSettings(manifest, {}, mJob.channels, mJob.channelWindows),
                store.dir());
    m.backend->setEmptySpaceMap(
        std::make_shared<render::EmptySpaceMap>(emptySpaceMap(store.index())));
    m.loadFallback(mJob);
    if (manifest.channelCount() > 1)
        setChannels(*m.backend,
                    channelSettings(manifest, m.fallback->percentiles(), mJob.channels,
                                    mJob.channelWindows),
                    store.dir());
    m.loader = std::make_unique<TileLoader>(store, loaderCache(mConfig), mConfig.prefetch,
                                            mConfig.loadThreads);
    m.params = mJob.params;
    for (size_t i : mConfig.tiles) {
        Impl::Tile t;
        t.index = i;
        t.col = mJob.wall.tiles[i].col;
        t.row = mJob.wall.tiles[i].row;
        m.tiles.push_back(std::move(t));
    }
}

NodeRenderer::~NodeRenderer() {
    if (!mImpl) return;
    mImpl->loader.reset();  // joins its thread before the store goes
    // The textures are freed in this node's context (windows of its own may have been current).
    mImpl->backend->makeCurrent();
}

int NodeRenderer::fallbackLevel() const {
    return mImpl->fallbackLevel;
}
std::string NodeRenderer::glDescription() const {
    return mImpl->backend->description();
}
render::Renderer NodeRenderer::renderer() const {
    return mImpl->backend->kind();
}

NodeStats NodeRenderer::stats() const {
    const auto& m = *mImpl;
    NodeStats s = m.stats;
    if (const auto& c = m.loader->cache()) {
        const auto cs = c->stats();
        s.cacheBytes = cs.bytesCached;
        s.cacheLimit = c->byteLimit();
        s.evictions = cs.evictions;
    }
    s.fallbackLevel = m.fallbackLevel;
    s.loading = m.loader->state() == TileLoader::State::Loading;
    s.prefetching = m.loader->state() == TileLoader::State::Prefetching;
    return s;
}

bool NodeRenderer::readyFor(int level) {
    auto& m = *mImpl;
    if (level >= m.fallbackLevel) return true;
    if (!m.plannedView) return false;
    m.poll();
    if (m.requestTile.empty()) return true;  // no tile of this node shows a loaded level
    const int want = m.loadLevel(level);
    return m.appliedLevel <= want || (m.pending && m.pending->level == want);
}

int NodeRenderer::finestLevel() const {
    int finest = INT_MAX;
    for (const auto& t : mImpl->tiles)
        if (t.budgetLevel) finest = std::min(finest, *t.budgetLevel);
    return finest;
}

std::vector<TileFrame> NodeRenderer::renderFrame(const FrameState& state) {
    auto& m = *mImpl;
    m.backend->makeCurrent();  // a node may also present into windows of its own
    m.loader->rethrow();
    m.poll();
    bool changed = m.applySettings(state, mJob);
    if (state.interacting)
        m.followView(state, mJob);
    else if (state.view != m.plannedView)
        changed = m.planStillView(state, mJob) || changed;
    const bool fallbackFrame =
        state.interacting || (!state.waitForLoads && state.targetLevel >= m.fallbackLevel);
    if (!fallbackFrame) {
        const int before = m.appliedLevel;
        // Normally loaded already: the front-end steps only when every node is ready.
        m.applyUpTo(state.waitForLoads ? 0 : state.targetLevel);
        changed = changed || m.appliedLevel != before;
    }

    // The wall at rest: the same still state draws the same pictures.
    const FrameKey key{state.view,        state.interacting,    state.waitForLoads,
                       state.targetLevel, state.fallbackBudget, m.params.method,
                       m.params.mode};
    if (!changed && !state.interacting && key == m.lastKey && !m.lastFrame.empty()) {
        auto out = m.lastFrame;
        for (auto& f : out)
            f.clipMs = f.loadMs = f.uploadMs = f.renderMs = f.readMs = 0, f.warnings.clear();
        return out;
    }
    std::vector<TileFrame> out;
    for (auto& t : m.tiles) out.push_back(m.drawTile(t, state, fallbackFrame, mJob, mConfig));
    m.lastKey = key;
    m.lastFrame = out;
    return out;
}

}  // namespace voxwall::node
