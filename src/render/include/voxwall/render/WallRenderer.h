// voxwall/render/WallRenderer.h — renders the tiles of a wall plan from a store, one process
// for every tile (the cluster module hands each node its own tiles).
//
// Per tile (paper 6.2): the planned box is widened by one voxel of its level on each side
// (clamped to the volume), so trilinear interpolation at the tile's edge sees the same
// neighbours as the next tile; it is read at the planned level from brick prefixes, uploaded
// as one texture, placed by its p, q, and drawn with the tile's objectToClip. The resident
// fallback texture is loaded once, on first use.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "voxwall/render/FallbackTexture.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render {

struct WallRenderOptions {
    RenderParams params;
    double scale = 1.0;         ///< tile pixels are widthPx*scale x heightPx*scale
    bool fallbackOnly = false;  ///< draw every tile from the fallback texture
    uint64_t fallbackBudget = uint64_t{1} << 24;  ///< voxels
    uint64_t textureBytes = UINT64_MAX;           ///< per texture (tile and fallback)
    std::vector<std::pair<int, int>> tiles;       ///< (col, row) subset; empty: all
    unsigned loadThreads = 0;                     ///< store reader threads (0: all cores)
    int repeat = 1;  ///< draws per tile; renderMs is the fastest (benchmarks)
};

struct TileResult {
    int col = 0, row = 0;
    std::optional<Box3i> box;  ///< level-0 voxels loaded (the plan's, widened); nullopt: no data
    std::optional<int> level;  ///< level drawn (coarser than planned after a bad brick)
    int64_t voxels = 0;        ///< voxels in the texture
    bool fallback = false;     ///< drawn from the fallback texture
    double clipMs = 0, loadMs = 0, uploadMs = 0, renderMs = 0, readMs = 0;
    std::vector<std::string> warnings;
    FloatImage image;  ///< widthPx*scale x heightPx*scale, premultiplied
};

class WallRenderer {
  public:
    /// Draws with `backend` (which outlives it). The store and TF are used for every tile.
    WallRenderer(const store::VolumeStore& store, TileBackend& backend, const TransferFunction& tf);
    ~WallRenderer();

    /// Renders the plan's tiles in order, handing each to `sink` as soon as it is done (so
    /// that only one tile image is alive at a time). clipMs: planning time to attribute to
    /// each tile.
    void render(const view::WallPlan& plan, const WallRenderOptions& options,
                const std::function<void(TileResult&)>& sink, double clipMs = 0);

    const FallbackTexture& fallback(const WallRenderOptions& options);
    /// Frees the fallback texture; the next fallback() loads it again (with a new budget).
    void dropFallback() { mFallback.reset(); }
    TileBackend& backend() { return mBackend; }

  private:
    const store::VolumeStore& mStore;
    TileBackend& mBackend;
    std::unique_ptr<FallbackTexture> mFallback;
};

/// VolumeInfo of a store: dims, spacing, sample type, value range of the stored bricks.
VolumeInfo volumeInfo(const store::Manifest& m);

}  // namespace voxwall::render
