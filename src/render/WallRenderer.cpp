// WallRenderer.cpp — the per-tile load/upload/draw/read loop, with timings.
#include "voxwall/render/WallRenderer.h"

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

WallRenderer::WallRenderer(const store::VolumeStore& store, TileBackend& backend,
                           const TransferFunction& tf)
    : mStore(store), mBackend(backend) {
    mBackend.setTransferFunction(tf);
    mBackend.setEmptySpaceMap(
        std::make_shared<EmptySpaceMap>(EmptySpaceMap::fromManifest(store.manifest())));
}

WallRenderer::~WallRenderer() = default;

const FallbackTexture& WallRenderer::fallback(const WallRenderOptions& o) {
    if (!mFallback) {
        mFallback =
            std::make_unique<FallbackTexture>(mStore, mBackend, o.fallbackBudget, o.textureBytes);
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
        mBackend.begin(w, h);
        if (tp.box) {
            std::unique_ptr<TileVolume> own;
            const TileVolume* vol = nullptr;
            if (o.fallbackOnly) {
                vol = &fallback(o).texture();
                r.fallback = true;
                r.box = mStore.manifest().volumeBox();
            } else {
                r.box = store::widenBox(*tp.box, *tp.level, dims);
                auto read = store::readLevelOrCoarser(
                    mStore, *tp.level, *r.box,
                    {.threads = o.loadThreads, .maxEdge = mBackend.maxVolumeEdge()});
                r.loadMs = read.ms;
                r.warnings = std::move(read.warnings);
                own = mBackend.upload(levelData(std::move(read.volume)), &r.uploadMs);
                vol = own.get();
            }
            r.level = vol->level();
            r.voxels = vol->dims().product();
            for (int i = 0; i < std::max(o.repeat, 1); ++i) {
                if (i > 0) mBackend.begin(w, h);
                const Stopwatch watch;
                mBackend.draw(*vol, tp.view.objectToClip, o.params);
                const double ms = watch.ms();
                r.renderMs = i == 0 ? ms : std::min(r.renderMs, ms);
            }
        }
        const Stopwatch reading;
        r.image = mBackend.read();
        r.readMs = reading.ms();
        for (const auto& wmsg : r.warnings) spdlog::warn("tile ({},{}): {}", r.col, r.row, wmsg);
        sink(r);
    }
}

}  // namespace voxwall::render
