// StoreSummary.cpp — the store's summary as JSON (`voxwall info --json`).
#include "voxwall/store/StoreSummary.h"

namespace voxwall::store {

nlohmann::json summaryJson(const Manifest& m) {
    nlohmann::json j;
    j["dims"] = {m.dims.x, m.dims.y, m.dims.z};
    j["sample_type"] = std::string(sampleTypeName(m.sampleType));
    nlohmann::json ch = nlohmann::json::array();
    for (const auto& c : m.channels)
        ch.push_back({{"name", c.name}, {"colour", colourText(c.colour)}});
    j["channels"] = std::move(ch);
    j["interpretation"] = io::toString(m.interpretation);
    j["colour_transform"] = m.rct ? "rct" : "none";
    j["spacing"] = m.spacing;
    j["depth"] = m.depth;
    j["levels"] = m.maxLevel();  // levels 0..levels are readable
    j["brick_levels"] = m.levels;
    j["upper_levels"] = m.upperLevels.size();
    j["files"] = m.filesStored();
    j["layout"] = layoutName(m.layout);
    j["shards"] = m.layout == BrickLayout::Shards ? m.sharded.shards : 0;
    j["index_bytes"] = m.indexBytes();
    j["brick_size"] = {m.brickSize.x, m.brickSize.y, m.brickSize.z};
    j["bricks_total"] = m.bricksTotal();
    j["bricks_stored"] = m.storedBricks();
    j["bytes_raw"] = m.bytesRaw();
    j["bytes_stored"] = m.bytesStored();
    std::vector<uint64_t> perLevel;
    std::vector<std::array<int64_t, 3>> levelDims;
    for (int k = 0; k <= m.maxLevel(); ++k) {
        perLevel.push_back(m.bytesForLevel(k));
        const Vec3i d = m.levelDims(k);
        levelDims.push_back({d.x, d.y, d.z});
    }
    j["bytes_per_level"] = perLevel;
    j["level_dims"] = levelDims;
    j["background"] = m.background;
    j["threshold"] = m.threshold;
    j["max_error"] = m.maxError;
    j["lossless"] = m.maxError == 0;
    j["value_mapping"] = m.toJson()["value_mapping"];
    j["source"] = m.source;
    return j;
}

}  // namespace voxwall::store
