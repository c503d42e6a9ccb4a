// WallPlan: per-tile frustum clipping of the stored bricks and level selection (paper 6.1).
#include "voxwall/view/WallPlan.h"

#include <algorithm>
#include <cmath>

#include "voxwall/core/Error.h"

namespace voxwall::view {

namespace {

// Rectangles that only touch (up to rounding) do not overlap: a volume edge lying exactly on a
// tile border belongs to one side only.
constexpr double kTouchPx = 1e-6;

bool overlaps(const wall::Rect& a, const wall::Rect& b) {
    return std::min(a.right(), b.right()) - std::max(a.x, b.x) > kTouchPx &&
           std::min(a.bottom(), b.bottom()) - std::max(a.y, b.y) > kTouchPx;
}

glm::dvec3 toObject(Vec3i v, Vec3i dims) {
    return {double(v.x) / double(dims.x), double(v.y) / double(dims.y),
            double(v.z) / double(dims.z)};
}

TileView makeTileView(const WallCamera& camera, const wall::Wall& wall, const wall::Tile& tile) {
    return {tile.col, tile.row, wall.tileWidthPx, wall.tileHeightPx, camera.tileObjectToClip(tile)};
}

/// Finest level whose voxels cover at least one tile pixel: k with v0 * 2^k >= 1.
int screenLevelFor(double pixelsPerVoxel, int maxLevel) {
    int k = 0;
    while (k < maxLevel && pixelsPerVoxel * double(int64_t{1} << k) < 1.0 - 1e-9) ++k;
    return k;
}

}  // namespace

const char* lodName(PlanOptions::Lod lod) {
    return lod == PlanOptions::Screen ? "screen" : "budget";
}

int levelForBudget(Vec3i size, uint64_t budget, int maxLevel) {
    VOXWALL_CHECK(maxLevel >= 0 && maxLevel < 62);
    int level = 0;
    while (level < maxLevel && uint64_t(ceilDiv(size, int64_t{1} << level).product()) > budget)
        ++level;
    return level;
}

glm::dvec3 volumeExtent(const store::Manifest& m) {
    return {double(m.dims.x) * m.spacing[0], double(m.dims.y) * m.spacing[1],
            double(m.dims.z) * m.spacing[2]};
}

TileView tileView(const wall::Wall& wall, const ViewParams& params, glm::dvec3 extent, int col,
                  int row) {
    const wall::Tile& tile = wall.tile(col, row);
    return makeTileView(WallCamera(wall, params, extent), wall, tile);
}

namespace {

// Projected rectangles of the index's groups, and of each group's bricks once a planned tile
// overlaps the group (a sub-box projects inside its box's rectangle).
class GroupRects {
  public:
    GroupRects(const store::BrickIndex& index, const WallCamera& camera)
        : mIndex(index),
          mCamera(camera),
          mDims(index.manifest().dims),
          mBricks(index.groupCount()),
          mDone(index.groupCount(), false) {
        for (size_t g = 0; g < index.groupCount(); ++g) {
            const Box3i b = index.groupBox(g);
            mGroups.push_back(project(b));
        }
    }
    const std::optional<wall::Rect>& group(size_t g) const { return mGroups[g]; }
    const std::vector<std::optional<wall::Rect>>& bricks(size_t g) {
        if (!mDone[g]) {
            for (const auto& b : mIndex.groupBricks(g)) mBricks[g].push_back(project(b.box));
            mDone[g] = true;
        }
        return mBricks[g];
    }

  private:
    std::optional<wall::Rect> project(const Box3i& b) const {
        return mCamera.projectBoxToWallPixels(toObject(b.lo, mDims), toObject(b.hi, mDims));
    }
    const store::BrickIndex& mIndex;
    const WallCamera& mCamera;
    Vec3i mDims;
    std::vector<std::optional<wall::Rect>> mGroups;
    std::vector<std::vector<std::optional<wall::Rect>>> mBricks;
    std::vector<bool> mDone;
};

}  // namespace

WallPlan planWall(const store::Manifest& manifest, const wall::Wall& wall, const ViewParams& params,
                  const PlanOptions& options) {
    if (manifest.layout != store::BrickLayout::Files)
        throw ValueError("a sharded store's bricks are planned through its brick index");
    const store::BrickIndex index(manifest, nullptr);
    return planWall(index, wall, params, options);
}

WallPlan planWall(const store::BrickIndex& index, const wall::Wall& wall, const ViewParams& params,
                  const PlanOptions& options) {
    const store::Manifest& manifest = index.manifest();
    const WallCamera camera(wall, params, volumeExtent(manifest));
    const Vec3i dims = manifest.dims;
    // Project every group once, and the bricks of the groups a planned tile overlaps (the
    // paper's gluProject of a brick's 8 corners).
    GroupRects rects(index, camera);
    std::vector<bool> planned(wall.tiles.size(), options.onlyTiles.empty());
    for (size_t t : options.onlyTiles)
        if (t < planned.size()) planned[t] = true;

    // A level-0 voxel's smallest edge in world units, for the screen policy.
    const glm::dvec3 axis = camera.objectAxisLengths();
    const double voxelEdge =
        std::min({axis.x / double(dims.x), axis.y / double(dims.y), axis.z / double(dims.z)});

    WallPlan plan;
    plan.budget = options.budget;
    plan.lod = lodName(options.lod);
    double levelSum = 0, percentSum = 0;
    for (size_t ti = 0; ti < wall.tiles.size(); ++ti) {
        const auto& tile = wall.tiles[ti];
        TilePlan tp;
        tp.col = tile.col;
        tp.row = tile.row;
        tp.node = tile.node;
        tp.view = makeTileView(camera, wall, tile);
        const wall::Rect tileRect = wall.tileRectPx(tile);
        Box3i box;
        for (size_t g = 0; planned[ti] && g < index.groupCount(); ++g) {
            if (!rects.group(g) || !overlaps(*rects.group(g), tileRect)) continue;
            const auto& brickRects = rects.bricks(g);
            const auto& bricks = index.groupBricks(g);
            for (size_t i = 0; i < bricks.size(); ++i) {
                if (!brickRects[i] || !overlaps(*brickRects[i], tileRect)) continue;
                tp.storedBricks.push_back(&bricks[i]);
                box = unite(box, bricks[i].box);
            }
        }
        tp.bricks = int(tp.storedBricks.size());
        if (!tp.storedBricks.empty()) {
            box = intersect(box, manifest.volumeBox());
            tp.box = box;
            const int budgetLevel = levelForBudget(box.size(), options.budget, manifest.maxLevel());
            const double depth = camera.minDepth(toObject(box.lo, dims), toObject(box.hi, dims));
            const int screenLevel =
                screenLevelFor(camera.worldLengthToPixels(voxelEdge, depth), manifest.maxLevel());
            tp.budgetLevel = budgetLevel;
            tp.screenLevel = screenLevel;
            const int level = options.lod == PlanOptions::Screen
                                  ? std::max(budgetLevel, screenLevel)
                                  : budgetLevel;
            tp.level = level;
            tp.voxels = toLevel(box, level).volume();
            tp.overBudget = uint64_t(tp.voxels) > options.budget;
            if (manifest.isUpperLevel(level))
                tp.bytes = index.upperBytes(level, box);
            else
                for (const store::BrickRecord* b : tp.storedBricks)
                    tp.bytes += b->prefixBytes.at(size_t(level));
            ++plan.tilesWithData;
            levelSum += level;
            percentSum += 100.0 * double(tp.voxels) / double(box.volume());
        }
        plan.tiles.push_back(std::move(tp));
    }
    if (plan.tilesWithData > 0) {
        plan.averageLevel = levelSum / plan.tilesWithData;
        plan.percentVoxels = percentSum / plan.tilesWithData;
    }
    return plan;
}

}  // namespace voxwall::view
