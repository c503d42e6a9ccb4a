// voxwall/view/PlanJson.h — the JSON that `voxwall plan --json` and a render's stats.json share:
// what was planned (store, volume, wall, view, budget, lod) and, per tile, where it is and what
// it shows (col, row, level, box, voxels). One writer, so that the two files read alike.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/core/Vec3.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::view {

/// The value, or null.
template <class T>
nlohmann::json orNull(const std::optional<T>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

/// [x, y, z]
nlohmann::json vecJson(Vec3i v);

/// store (as given), dims, levels, wall (its name), view (ViewParams::toJson), budget (voxels per
/// tile), lod ("budget" or "screen").
nlohmann::json planHeadJson(const std::string& store, const store::Manifest& manifest,
                            const std::string& wall, const ViewParams& view, uint64_t budget,
                            const std::string& lod);

/// One tile: col, row, level (null: no data), box ({"lo", "hi"}: level-0 voxels, half-open; or
/// null), voxels.
nlohmann::json tileJson(int col, int row, const std::optional<int>& level,
                        const std::optional<Box3i>& box, int64_t voxels);

/// The whole plan, as `voxwall plan --json` prints it: the head, the octree depth, per tile its
/// level, box, node, host, budget and screen levels, bytes and bricks, and the totals.
nlohmann::json planJson(const std::string& store, const store::Manifest& manifest,
                        const wall::Wall& wall, const ViewParams& view, const WallPlan& plan);

}  // namespace voxwall::view
