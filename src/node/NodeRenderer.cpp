// NodeRenderer.cpp — a node's frame: plan on a new still view, show fallback or loaded levels.
#include "voxwall/node/NodeRenderer.h"

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/TileLoader.h"
#include "voxwall/render/EglContext.h"
#include "voxwall/render/FallbackTexture.h"
#include "voxwall/render/Framebuffer.h"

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

struct NodeRenderer::Impl {
    struct Tile {
        size_t index = 0;
        int col = 0, row = 0;
        view::TileView view;
        std::optional<Box3i> planBox;
        std::optional<int> budgetLevel;
        std::optional<render::VolumeTexture> texture;
        Box3i textureBox0;
        double loadMs = 0, uploadMs = 0;  ///< of the batch that last changed the texture
        std::vector<std::string> warnings;
        bool fresh = false;  ///< changed since the last frame (its times go into that frame)
    };

    Impl(store::VolumeStore& s, render::GlPlatform platform) : store(s), context(platform) {}

    store::VolumeStore& store;
    render::EglContext context;  // before everything that needs GL, destroyed after it
    std::unique_ptr<render::WallRenderer> wallRenderer;
    std::unique_ptr<render::Framebuffer> framebuffer;
    std::unique_ptr<TileLoader> loader;
    std::vector<Tile> tiles;
    render::RenderParams params;
    std::string plannedView;  ///< JSON of the still view the tiles are planned for ("" none)
    int fallbackLevel = 0;
    // The loads of the planned view: request i is tiles[requestTile[i]]; batches come for
    // levels startLevel, startLevel-1, ..., loadFinest; appliedLevel is the last one uploaded
    // (INT_MAX: none), pending the next one, taken from the loader but not shown yet.
    std::vector<size_t> requestTile;
    int loadFinest = INT_MAX, appliedLevel = INT_MAX;
    std::optional<LevelBatch> pending;
    NodeStats stats;
    // The last frame, reused while the state does not change (a wall at rest).
    std::string lastKey;
    std::vector<TileFrame> lastFrame;

    void dropPlan() {
        loader->cancel();
        plannedView.clear();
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
        const Vec3i dims = store.manifest().dims;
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
                t.texture.emplace(
                    render::uploadOrCoarser(std::move(v), dims, t.warnings, &t.uploadMs));
                t.loadMs = b.tileMs[i];
                t.fresh = true;
            }
            stats.refine += b.stats;
            ++stats.refineSteps;
            appliedLevel = b.level;
        }
    }
};

NodeRenderer::NodeRenderer(store::VolumeStore& store, NodeSetup setup, render::GlPlatform platform)
    : mImpl(std::make_unique<Impl>(store, platform)), mSetup(std::move(setup)) {
    auto& m = *mImpl;
    m.wallRenderer = std::make_unique<render::WallRenderer>(store, mSetup.tf);
    m.fallbackLevel = m.wallRenderer->fallback(mSetup.options).level();
    m.loader = std::make_unique<TileLoader>(store, mSetup.prefetch);
    m.params = mSetup.options.params;
    for (size_t i : mSetup.tiles) {
        Impl::Tile t;
        t.index = i;
        t.col = mSetup.wall.tiles[i].col;
        t.row = mSetup.wall.tiles[i].row;
        m.tiles.push_back(std::move(t));
    }
}

NodeRenderer::~NodeRenderer() {
    if (!mImpl) return;
    mImpl->loader.reset();  // joins its thread before the store's cache goes
    // The textures are freed in this node's context (windows of its own may have been current).
    mImpl->context.makeCurrent();
}

int NodeRenderer::fallbackLevel() const {
    return mImpl->fallbackLevel;
}
std::string NodeRenderer::glDescription() const {
    return mImpl->context.description();
}

NodeStats NodeRenderer::stats() const {
    const auto& m = *mImpl;
    NodeStats s = m.stats;
    if (const auto& c = m.store.cache()) {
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
    if (m.plannedView.empty()) return false;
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
    m.context.makeCurrent();  // a node may also present into windows of its own
    m.loader->rethrow();
    m.poll();
    auto& renderer = m.wallRenderer->renderer();
    bool changed = false;
    if (state.tf) {
        renderer.setTransferFunction(*state.tf);
        changed = true;
    }
    if (state.method) m.params.method = *state.method;
    if (state.mode) m.params.mode = *state.mode;
    if (state.fallbackBudget && *state.fallbackBudget != mSetup.options.fallbackBudget) {
        m.dropPlan();  // which tiles load depends on the fallback's level
        m.wallRenderer->dropFallback();
        mSetup.options.fallbackBudget = *state.fallbackBudget;
        m.fallbackLevel = m.wallRenderer->fallback(mSetup.options).level();
        changed = true;
    }
    const auto& manifest = m.store.manifest();
    const auto& o = mSetup.options;

    if (state.interacting) {
        // Moving: no clipping, no loads (the paper's point: clipping is too slow for
        // interactive rates); every tile draws the resident fallback texture.
        if (!m.plannedView.empty()) m.dropPlan();
        const glm::dvec3 extent = view::volumeExtent(manifest);
        for (auto& t : m.tiles)
            t.view = view::tileView(mSetup.wall, state.view, extent, t.col, t.row);
    } else if (const std::string key = state.view.toJson().dump(); key != m.plannedView) {
        m.dropPlan();
        // The cache from the first plan on: the fallback (and the viewer's coarser ones while it
        // calibrates) are resident on the GPU, their bricks need no RAM copy. The loader has
        // never run yet, so no thread reads the store's cache pointer while it is set.
        if (mSetup.cacheBytes > 0 && !m.store.cache())
            m.store.setCache(std::make_shared<store::BrickCache>(mSetup.cacheBytes));
        const auto plan = view::planWall(manifest, mSetup.wall, state.view, mSetup.plan);
        std::vector<TileRequest> requests;
        for (size_t s = 0; s < m.tiles.size(); ++s) {
            auto& t = m.tiles[s];
            const auto& tp = plan.tiles[t.index];
            t.view = tp.view;
            t.planBox = tp.box;
            t.budgetLevel = tp.level;
            if (!tp.box) continue;
            // A tile whose budget level is the fallback's or coarser shows the fallback.
            if (!state.waitForLoads && *tp.level >= m.fallbackLevel) continue;
            requests.push_back({t.col, t.row, *tp.box, *tp.level});
            m.requestTile.push_back(s);
            m.loadFinest = std::min(m.loadFinest, *tp.level);
        }
        if (!requests.empty()) {
            // Progressive: start one level below the fallback (the fallback shows that level
            // already); a plain render loads every tile's final level at once.
            const int start =
                state.waitForLoads ? m.loadFinest : std::max(m.loadFinest, m.fallbackLevel - 1);
            m.loader->start(std::move(requests), start);
        }
        m.plannedView = key;
        changed = true;
    }
    const bool fallbackFrame =
        state.interacting || (!state.waitForLoads && state.targetLevel >= m.fallbackLevel);
    if (!fallbackFrame) {
        const int before = m.appliedLevel;
        // Normally loaded already: the front-end steps only when every node is ready.
        m.applyUpTo(state.waitForLoads ? 0 : state.targetLevel);
        changed = changed || m.appliedLevel != before;
    }

    // The wall at rest: the same still state draws the same pictures.
    nlohmann::json keyJson = state.toJson();
    keyJson.erase("frame");
    keyJson.erase("tf");
    keyJson.erase("method");
    keyJson.erase("mode");
    keyJson["params"] = {render::methodName(m.params.method), render::modeName(m.params.mode)};
    const std::string frameKey = keyJson.dump();
    if (!changed && !state.interacting && frameKey == m.lastKey && !m.lastFrame.empty()) {
        auto out = m.lastFrame;
        for (auto& f : out) f.loadMs = f.uploadMs = f.renderMs = 0, f.warnings.clear();
        return out;
    }

    std::vector<TileFrame> out;
    for (size_t s = 0; s < m.tiles.size(); ++s) {
        auto& t = m.tiles[s];
        TileFrame f;
        f.col = t.col;
        f.row = t.row;
        const int w = std::max(1, int(std::lround(t.view.widthPx * o.scale)));
        const int h = std::max(1, int(std::lround(t.view.heightPx * o.scale)));
        if (!m.framebuffer || m.framebuffer->width() != w || m.framebuffer->height() != h)
            m.framebuffer = std::make_unique<render::Framebuffer>(w, h);
        m.framebuffer->clear();
        const render::VolumeTexture* tex = nullptr;
        const bool showsData = state.interacting || t.planBox.has_value();
        if (showsData) {
            if (fallbackFrame || !t.texture) {
                tex = &m.wallRenderer->fallback(o).texture();
                f.fallback = true;
            } else {
                tex = &*t.texture;
                f.box = t.textureBox0;
                if (t.fresh) {
                    f.loadMs = t.loadMs;
                    f.uploadMs = t.uploadMs;
                    f.warnings = t.warnings;
                    t.fresh = false;
                }
            }
            f.level = tex->level();
            f.voxels = tex->dims().product();
        }
        const Stopwatch drawing;
        if (tex) renderer.render(*tex, t.view.objectToClip, m.params, *m.framebuffer);
        f.image = m.framebuffer->read().toImage(m.params.background);
        f.renderMs = drawing.ms();
        for (const auto& wmsg : f.warnings) spdlog::warn("tile ({},{}): {}", f.col, f.row, wmsg);
        out.push_back(std::move(f));
    }
    m.lastKey = frameKey;
    m.lastFrame = out;
    return out;
}

}  // namespace voxwall::node
