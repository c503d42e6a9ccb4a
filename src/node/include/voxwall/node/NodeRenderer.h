// voxwall/node/NodeRenderer.h — one render node's share of the wall: its tiles, their
// progressively refined textures and the resident fallback texture. MPI-free: ClusterWorker
// drives it from frame states received over MPI, and a single process drives it directly.
//
// Per still view each tile's subvolume (the plan's box, paper 6.1) is loaded by a TileLoader:
// first at the level below the fallback's, then one level finer at a time,
// reading only each brick's next detail chunk (or taking it from the node's BrickCache), down
// to the tile's budget level; when done, it prefetches the hull around each tile into the
// cache. The next level loads while the current one is shown. The texture uploaded for level k
// holds the plan's box widened by one level-k voxel on each side (store::widenBox), so a
// tile's final picture is the one a single-process `voxwall render` draws. A still frame whose
// state equals the last one's (the wall at rest) reuses the last pictures.
#pragma once

#include <climits>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/node/FrameState.h"
#include "voxwall/node/Job.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::node {

/// What a node's loads read so far (cumulative) and its cache, for HUDs and logs.
struct NodeStats {
    store::ReadStats refine;    ///< the tiles' level loads
    store::ReadStats prefetch;  ///< idle prefetch
    uint64_t cacheBytes = 0, cacheLimit = 0, evictions = 0;
    int refineSteps = 0;  ///< level batches applied
    bool loading = false, prefetching = false;
    bool cacheFull = false;  ///< the last prefetch stopped rather than evict
    int fallbackLevel = 0;   ///< of the fallback texture now (the coarsest of the nodes)
};

/// One tile of one frame, as drawn.
struct TileFrame {
    int col = 0, row = 0;
    std::optional<int> level;  ///< nullopt: the tile shows no data
    bool fallback = false;     ///< drawn from the fallback texture
    /// The level drawn is the finest this tile will get (its budget level, or level 0 while
    /// no still view is planned): no refinement is to come, whether or not it is the fallback's.
    bool finest = false;
    std::optional<Box3i> box;  ///< level-0 voxels of the texture (nullopt: fallback / no data)
    int64_t voxels = 0;
    double loadMs = 0;    ///< loader time spent on the level drawn (0 when reused)
    double clipMs = 0;    ///< planning time per tile of the view (0 after the first frame)
    double uploadMs = 0;  ///< 0 when the texture was already resident
    double renderMs = 0;  ///< the draw (the fastest of job.repeat for a plain render)
    double readMs = 0;    ///< reading the picture back
    std::vector<std::string> warnings;
    render::Image image;  ///< 8-bit, over the background (empty without config.readBack)
    /// Without config.readBack: the picture where the backend drew it (TilePicture.h).
    std::shared_ptr<const render::TilePicture> picture;
};

class NodeRenderer {
  public:
    /// Draws config.tiles of the job. Makes its backend (config.renderer: a headless GL context
    /// on config.platform, or the CPU), loads the fallback, builds the TileLoader with a
    /// BrickCache of config.cacheBytes (if any; the store is not changed).
    /// RuntimeError for GL, store errors as VolumeStore's.
    NodeRenderer(store::VolumeStore& store, const Job& job, NodeConfig config);
    ~NodeRenderer();
    NodeRenderer(const NodeRenderer&) = delete;
    NodeRenderer& operator=(const NodeRenderer&) = delete;

    /// Draws every tile of this node for the frame (making its context current first).
    /// Rethrows a loader thread's error.
    std::vector<TileFrame> renderFrame(const FrameState& state);

    /// Every tile that shows data has level max(level, its budget level) loaded (or level is at
    /// or above the fallback's). What the front-end's refinement clock waits for.
    bool readyFor(int level);
    /// The finest level any of this node's tiles uses (INT_MAX if none shows data), for the
    /// current still view.
    int finestLevel() const;
    int fallbackLevel() const;
    /// What draws the tiles: the GL context's description, or the CPU ray caster's.
    std::string glDescription() const;
    /// Cpu or Gl: what `auto` (or the request) chose on this node.
    render::Renderer renderer() const;
    NodeStats stats() const;
    /// The job as this node draws it now (frames change its fallback budget and channels).
    const Job& job() const { return mJob; }
    const NodeConfig& config() const { return mConfig; }

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
    Job mJob;
    NodeConfig mConfig;
};

/// The tile's size in a WallMosaic of this wall (WallMosaic's rounding), so that nodes send
/// their tiles already downscaled and the front-end places them without resampling again.
std::pair<int, int> mosaicTileSize(const wall::Wall& wall, double tileScale, int maxWidth, int col,
                                   int row);

}  // namespace voxwall::node
