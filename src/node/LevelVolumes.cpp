// LevelVolumes.cpp — store data for the render backends, and the resident fallback volume.
#include "voxwall/node/LevelVolumes.h"

#include <algorithm>

#include "voxwall/view/WallPlan.h"

namespace voxwall::node {

render::VolumeInfo volumeInfo(const store::Manifest& m) {
    render::VolumeInfo info;
    info.dims = m.dims;
    info.spacing = {m.spacing[0], m.spacing[1], m.spacing[2]};
    info.sampleType = m.sampleType;
    uint32_t hi = 0;
    for (const auto& b : m.bricks) hi = std::max(hi, b.maxValue);
    info.valueRange = {0.0, double(hi > 0 ? hi : sampleMax(m.sampleType))};
    return info;
}

render::LevelData levelData(store::LevelVolume&& v) {
    render::LevelData d;
    d.level = v.level;
    d.box = v.box;
    d.sampleType = v.sampleType;
    d.samples = std::move(v.data);
    return d;
}

render::EmptySpaceMap emptySpaceMap(const store::Manifest& m) {
    render::EmptySpaceMap map(m.dims, m.brickSize);
    // Bricks that were not stored read as 0: their range stays [0, 0].
    const Vec3i grid = map.grid();
    for (const auto& b : m.bricks) {
        if (b.index.x >= grid.x || b.index.y >= grid.y || b.index.z >= grid.z) continue;
        map.setRange(b.index, b.minValue, b.maxValue);
    }
    return map;
}

int FallbackVolume::levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget) {
    const uint64_t byByte = byteBudget / m.voxelBytes();  // C samples per voxel
    return view::levelForBudget(m.dims, std::min(voxelBudget, byByte), m.levels);
}

FallbackVolume::FallbackVolume(const store::VolumeStore& store, render::TileBackend& backend,
                               uint64_t voxelBudget, uint64_t byteBudget) {
    const auto& m = store.manifest();
    auto r = store::readLevelOrCoarser(store, levelFor(m, voxelBudget, byteBudget), m.volumeBox(),
                                       {.maxEdge = backend.maxVolumeEdge()});
    mWarnings = std::move(r.warnings);
    mTimes.loadMs = r.ms;
    mVolume = backend.upload(levelData(std::move(r.volume)), &mTimes.uploadMs);
}

}  // namespace voxwall::node
