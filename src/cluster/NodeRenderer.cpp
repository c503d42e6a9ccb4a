// NodeRenderer.cpp — a node's frame: plan on a new still view, show fallback or loaded levels.
#include "voxwall/cluster/NodeRenderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "TileLoader.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/EglContext.h"
#include "voxwall/render/FallbackTexture.h"
#include "voxwall/render/Framebuffer.h"

namespace voxwall::cluster {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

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
        int textureLevel = -1;  ///< the level asked for (the texture may be coarser after bad data)
        Box3i textureBox0;
    };

    Impl(const store::VolumeStore& s, render::GlPlatform platform)
        : store(s), context(platform), loader(s) {}

    const store::VolumeStore& store;
    render::EglContext context;  // before everything that needs GL, destroyed after it
    std::unique_ptr<render::WallRenderer> wallRenderer;
    std::unique_ptr<render::Framebuffer> framebuffer;
    std::vector<Tile> tiles;
    std::string plannedView;  ///< JSON of the still view the tiles are planned for ("" none)
    int fallbackLevel = 0;
    TileLoader loader;

    void dropPlan() {
        loader.cancel();
        plannedView.clear();
        for (auto& t : tiles) {
            t.texture.reset();  // the old view's boxes: free the texture memory for the new ones
            t.textureLevel = -1;
            t.planBox.reset();
            t.budgetLevel.reset();
        }
    }
};

NodeRenderer::NodeRenderer(const store::VolumeStore& store, NodeSetup setup,
                           render::GlPlatform platform)
    : mImpl(std::make_unique<Impl>(store, platform)), mSetup(std::move(setup)) {
    auto& m = *mImpl;
    m.wallRenderer = std::make_unique<render::WallRenderer>(store, mSetup.tf);
    m.fallbackLevel = m.wallRenderer->fallback(mSetup.options).level();
    for (size_t i : mSetup.tiles) {
        Impl::Tile t;
        t.index = i;
        t.col = mSetup.wall.tiles[i].col;
        t.row = mSetup.wall.tiles[i].row;
        m.tiles.push_back(std::move(t));
    }
}

NodeRenderer::~NodeRenderer() = default;

int NodeRenderer::fallbackLevel() const {
    return mImpl->fallbackLevel;
}
std::string NodeRenderer::glDescription() const {
    return mImpl->context.description();
}

bool NodeRenderer::readyFor(int level) const {
    const auto& m = *mImpl;
    if (level >= m.fallbackLevel) return true;
    if (m.plannedView.empty()) return false;
    for (size_t s = 0; s < m.tiles.size(); ++s) {
        const auto& t = m.tiles[s];
        if (!t.planBox) continue;
        const int l = std::max(level, *t.budgetLevel);
        if (l >= m.fallbackLevel) continue;
        if (t.textureLevel != l && !m.loader.has(s, l)) return false;
    }
    return true;
}

int NodeRenderer::finestLevel() const {
    int finest = INT_MAX;
    for (const auto& t : mImpl->tiles)
        if (t.budgetLevel) finest = std::min(finest, *t.budgetLevel);
    return finest;
}

std::vector<TileFrame> NodeRenderer::renderFrame(const FrameState& state) {
    auto& m = *mImpl;
    m.loader.rethrowIfFailed();
    auto& renderer = m.wallRenderer->renderer();
    if (state.tf) renderer.setTransferFunction(*state.tf);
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
        const auto plan = view::planWall(manifest, mSetup.wall, state.view, mSetup.plan);
        std::vector<LoadRequest> requests;
        for (size_t s = 0; s < m.tiles.size(); ++s) {
            auto& t = m.tiles[s];
            const auto& tp = plan.tiles[t.index];
            t.view = tp.view;
            t.planBox = tp.box;
            t.budgetLevel = tp.level;
            if (!tp.box) continue;
            // Progressive: start one level below the fallback (the fallback shows that level
            // already); a plain render loads the final level at once.
            const int finalLevel = *tp.level;
            const int start =
                state.waitForLoads ? finalLevel : std::max(finalLevel, m.fallbackLevel - 1);
            if (!state.waitForLoads && finalLevel >= m.fallbackLevel) continue;
            requests.push_back({s, *tp.box, start, finalLevel});
        }
        m.loader.start(std::move(requests));
        m.plannedView = key;
    }

    std::vector<TileFrame> out;
    const Vec3i dims = manifest.dims;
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
            const bool useFallback =
                state.interacting ||
                (!state.waitForLoads &&
                 (state.targetLevel >= m.fallbackLevel || *t.budgetLevel >= m.fallbackLevel));
            if (useFallback) {
                tex = &m.wallRenderer->fallback(o).texture();
                f.fallback = true;
            } else {
                const int level = state.waitForLoads ? *t.budgetLevel
                                                     : std::max(state.targetLevel, *t.budgetLevel);
                if (t.textureLevel != level) {
                    // Normally loaded already: the front-end steps only when every node is ready.
                    LoadedLevel loaded = m.loader.take(s, level);
                    f.loadMs = loaded.loadMs;
                    f.warnings = std::move(loaded.warnings);
                    const int64_t scaleK = int64_t{1} << loaded.volume.level;
                    t.textureBox0 =
                        intersect({loaded.volume.box.lo * scaleK, loaded.volume.box.hi * scaleK},
                                  manifest.volumeBox());
                    t.texture.reset();
                    t.texture.emplace(render::uploadOrCoarser(std::move(loaded.volume), dims,
                                                              f.warnings, &f.uploadMs));
                    t.textureLevel = level;
                }
                tex = &*t.texture;
                f.box = t.textureBox0;
            }
            f.level = tex->level();
            f.voxels = tex->dims().product();
        }
        const auto t0 = Clock::now();
        if (tex) renderer.render(*tex, t.view.objectToClip, o.params, *m.framebuffer);
        f.image = m.framebuffer->read().toImage(o.params.background);
        f.renderMs = msSince(t0);
        for (const auto& wmsg : f.warnings) spdlog::warn("tile ({},{}): {}", f.col, f.row, wmsg);
        out.push_back(std::move(f));
    }
    return out;
}

}  // namespace voxwall::cluster
