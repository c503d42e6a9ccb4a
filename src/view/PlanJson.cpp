// PlanJson: the plan's JSON, shared by `voxwall plan --json` and stats.json.
#include "voxwall/view/PlanJson.h"

namespace voxwall::view {

nlohmann::json vecJson(Vec3i v) {
    return {v.x, v.y, v.z};
}

nlohmann::json planHeadJson(const std::string& store, const store::Manifest& manifest,
                            const std::string& wall, const ViewParams& view, uint64_t budget,
                            const std::string& lod) {
    return {{"store", store}, {"dims", vecJson(manifest.dims)}, {"levels", manifest.maxLevel()},
            {"wall", wall},   {"view", view.toJson()},          {"budget", budget},
            {"lod", lod}};
}

nlohmann::json tileJson(int col, int row, const std::optional<int>& level,
                        const std::optional<Box3i>& box, int64_t voxels) {
    return {{"col", col},
            {"row", row},
            {"level", orNull(level)},
            {"box", box ? nlohmann::json{{"lo", vecJson(box->lo)}, {"hi", vecJson(box->hi)}}
                        : nlohmann::json(nullptr)},
            {"voxels", voxels}};
}

nlohmann::json planJson(const std::string& storeName, const store::Manifest& m, const wall::Wall& w,
                        const ViewParams& v, const WallPlan& plan) {
    nlohmann::json j = planHeadJson(storeName, m, w.name, v, plan.budget, plan.lod);
    j["depth"] = m.depth;
    nlohmann::json tiles = nlohmann::json::array();
    uint64_t bytes = 0;
    for (const auto& t : plan.tiles) {
        nlohmann::json jt = tileJson(t.col, t.row, t.level, t.box, t.voxels);
        jt.update({{"node", t.node},
                   {"host", w.nodes.at(size_t(t.node)).host},
                   {"budget_level", orNull(t.budgetLevel)},
                   {"screen_level", orNull(t.screenLevel)},
                   {"bytes", t.bytes},
                   {"bricks", t.bricks},
                   {"over_budget", t.overBudget}});
        bytes += t.bytes;
        tiles.push_back(std::move(jt));
    }
    j["tiles"] = std::move(tiles);
    j["tiles_with_data"] = plan.tilesWithData;
    j["average_level"] =
        plan.tilesWithData ? nlohmann::json(plan.averageLevel) : nlohmann::json(nullptr);
    j["percent_voxels"] =
        plan.tilesWithData ? nlohmann::json(plan.percentVoxels) : nlohmann::json(nullptr);
    j["bytes_total"] = bytes;
    return j;
}

}  // namespace voxwall::view
