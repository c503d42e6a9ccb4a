// WallRenderer.cpp — the per-tile load/upload/draw/read loop, with timings.
#include "voxwall/render/WallRenderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"

namespace voxwall::render {

VolumeInfo volumeInfo(const store::Manifest& m) {
    VolumeInfo info;
    info.dims = m.dims;
    info.spacing = {m.spacing[0], m.spacing[1], m.spacing[2]};
    info.sampleType = m.sampleType;
    uint32_t hi = 0;
    for (const auto& b : m.bricks) hi = std::max(hi, b.maxValue);
    info.valueRange = {0.0, double(hi > 0 ? hi : sampleMax(m.sampleType))};
    return info;
}

WallRenderer::WallRenderer(const store::VolumeStore& store, const TransferFunction& tf)
    : mStore(store), mRenderer(std::make_unique<VolumeRenderer>(volumeInfo(store.manifest()))) {
    mRenderer->setTransferFunction(tf);
    mRenderer->setEmptySpaceMap(
        std::make_shared<EmptySpaceMap>(EmptySpaceMap::fromManifest(store.manifest())));
}

WallRenderer::~WallRenderer() = default;

const FallbackTexture& WallRenderer::fallback(const WallRenderOptions& o) {
    if (!mFallback) {
        mFallback = std::make_unique<FallbackTexture>(mStore, o.fallbackBudget, o.textureBytes);
        spdlog::info(
            "fallback texture: level {}, {} voxels, {:.0f} ms to load, {:.0f} ms to upload",
            mFallback->level(), toString(mFallback->texture().dims()), mFallback->times().loadMs,
            mFallback->times().uploadMs);
        for (const auto& w : mFallback->warnings()) spdlog::warn("fallback texture: {}", w);
    }
    return *mFallback;
}

void WallRenderer::render(const view::WallPlan& plan, const WallRenderOptions& o,
                          const std::function<void(TileResult&)>& sink, double clipMs) {
    VOXWALL_CHECK(o.scale > 0);
    const Vec3i dims = mStore.manifest().dims;
    std::unique_ptr<Framebuffer> fb;
    for (const auto& tp : plan.tiles) {
        if (!o.tiles.empty() &&
            std::find(o.tiles.begin(), o.tiles.end(), std::pair{tp.col, tp.row}) == o.tiles.end())
            continue;
        TileResult r;
        r.col = tp.col;
        r.row = tp.row;
        r.clipMs = clipMs;
        const int w = std::max(1, int(std::lround(tp.view.widthPx * o.scale)));
        const int h = std::max(1, int(std::lround(tp.view.heightPx * o.scale)));
        if (!fb || fb->width() != w || fb->height() != h) fb = std::make_unique<Framebuffer>(w, h);
        fb->clear();
        if (tp.box) {
            std::optional<VolumeTexture> own;
            const VolumeTexture* tex = nullptr;
            if (o.fallbackOnly) {
                tex = &fallback(o).texture();
                r.fallback = true;
                r.box = mStore.manifest().volumeBox();
            } else {
                r.box = store::widenBox(*tp.box, *tp.level, dims);
                auto v = readLevelOrCoarser(mStore, *tp.level, *r.box, r.warnings, &r.loadMs,
                                            o.loadThreads);
                own.emplace(uploadOrCoarser(std::move(v), dims, r.warnings, &r.uploadMs));
                tex = &*own;
            }
            r.level = tex->level();
            r.voxels = tex->dims().product();
            for (int i = 0; i < std::max(o.repeat, 1); ++i) {
                fb->clear();
                const Stopwatch watch;
                mRenderer->render(*tex, tp.view.objectToClip, o.params, *fb);
                glFinish();
                const double ms = watch.ms();
                r.renderMs = i == 0 ? ms : std::min(r.renderMs, ms);
            }
        }
        const Stopwatch reading;
        r.image = fb->read();
        r.readMs = reading.ms();
        for (const auto& wmsg : r.warnings) spdlog::warn("tile ({},{}): {}", r.col, r.row, wmsg);
        sink(r);
    }
}

}  // namespace voxwall::render
