// voxwall/view/WallPlan.h — out-of-core frustum clipping and wavelet level selection for every
// tile of a wall (the paper's section 6.1). Plain C++, no GL.
//
// Conventions:
// - Object space is [0,1]^3 over the whole level-0 volume; world space and the volume transform
//   are those of ViewParams.h; clip space is OpenGL's (x right, y up, NDC z in [-1,1], -1 near).
// - Boxes (Box3i) are in level-0 voxels, half-open [lo, hi).
// - Levels: 0 = full resolution, level k has ceil(d / 2^k) voxels per axis (the store's rule).
//
// Clipping (paper 6.1): every stored brick's 8 corners are projected to wall pixels with the
// whole-wall projection (in perspective after cutting the brick at the near plane, so bricks
// behind the eye or crossing the near plane are handled); the bounding rectangle is tested
// against each tile's rectangle (open overlap: sharing only an edge, within 1e-6 px, is no
// overlap); a tile's subvolume is the union box of its bricks (already clamped to the volume).
//
// Level: lod Budget = the finest k with (dx/2^k)(dy/2^k)(dz/2^k) <= budget (ceil per axis);
// lod Screen = the coarser of that and the finest level whose voxels are no smaller than the
// tile's pixels (smallest voxel edge, at the subvolume's nearest depth: never coarser than the
// screen can show). Both are clamped to manifest.maxLevel() (levels above the bricks included);
// overBudget says the coarsest stored
// level still exceeds the budget.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/core/Vec3.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallCamera.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::view {

/// What one tile shows: objectToClip maps object space [0,1]^3 to this tile's clip space (its
/// sub-rectangle of the whole-wall ortho box, or its off-axis sub-frustum), bezels compensated.
struct TileView {
    int col = 0, row = 0;
    int widthPx = 0, heightPx = 0;
    glm::dmat4 objectToClip{1.0};
};

struct PlanOptions {
    enum Lod { Budget, Screen };
    uint64_t budget = uint64_t{1} << 24;  ///< max voxels per tile texture (the paper's 16.7 M)
    Lod lod = Budget;
    /// Tiles to plan (indices into wall.tiles); empty: all. The others get their view only: a
    /// node plans its own tiles and reads no index of a shard that none of them shows.
    std::vector<size_t> onlyTiles;
};

const char* lodName(PlanOptions::Lod lod);

struct TilePlan {
    int col = 0, row = 0, node = 0;
    TileView view;
    std::optional<Box3i> box;  ///< level-0 voxels, half-open; nullopt: the tile shows no data
    std::optional<int> level;  ///< chosen level (nullopt with box)
    int64_t voxels = 0;        ///< voxels of box at level
    uint64_t bytes = 0;        ///< brick-file bytes to read: sum of prefixBytes[level] (above the
                               ///< bricks: that level's bricks in the box)
    int bricks = 0;            ///< number of intersecting stored bricks
    /// The intersecting stored bricks (records of the index planned with), in its group order.
    std::vector<const store::BrickRecord*> storedBricks;
    bool overBudget = false;  ///< even level manifest.maxLevel() exceeds it
    // Both policies, whatever lod chose (nullopt with box):
    std::optional<int> budgetLevel;  ///< finest level within the budget (clamped)
    std::optional<int> screenLevel;  ///< finest level whose voxels are >= one tile pixel (clamped)
};

struct WallPlan {
    std::vector<TilePlan> tiles;  ///< in wall.tiles order (row-major from the top-left)
    /// Mean level over the tiles that show data (0 if none does).
    double averageLevel = 0;
    /// Mean over the tiles that show data of 100 * voxels / (voxels of box at level 0): the
    /// percentage of the original voxels shown (the paper's Fig. 7(b)); 0 if no tile shows data.
    double percentVoxels = 0;
    uint64_t budget = 0;
    std::string lod;  ///< "budget" or "screen"
    int tilesWithData = 0;
};

/// The paper's loop: the finest k (0..maxLevel) with ceil(x/2^k)*ceil(y/2^k)*ceil(z/2^k) <= budget;
/// maxLevel if none is. Used for each tile's subvolume and for the fallback texture (whole dims).
int levelForBudget(Vec3i size, uint64_t budget, int maxLevel);

/// The physical extent of a store's volume: dims * spacing.
glm::dvec3 volumeExtent(const store::Manifest& manifest);

/// A tile's view without a manifest: volumeExtent = dims * spacing (any unit, only ratios
/// matter). ValueError if (col, row) is not a tile of the wall or the view is invalid.
TileView tileView(const wall::Wall& wall, const ViewParams& params, glm::dvec3 volumeExtent,
                  int col, int row);

/// Clips the stored bricks against every tile and picks each tile's level. A group of bricks
/// (a shard) whose box misses a tile is not looked into for it: its index is read only if some
/// planned tile shows part of it.
WallPlan planWall(const store::BrickIndex& index, const wall::Wall& wall, const ViewParams& params,
                  const PlanOptions& options);
/// The same for a store of the files layout, from its manifest's brick list (ValueError for a
/// sharded store, whose bricks are in its index).
WallPlan planWall(const store::Manifest& manifest, const wall::Wall& wall, const ViewParams& params,
                  const PlanOptions& options);

}  // namespace voxwall::view
