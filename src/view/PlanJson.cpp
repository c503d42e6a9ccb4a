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

}  // namespace voxwall::view
