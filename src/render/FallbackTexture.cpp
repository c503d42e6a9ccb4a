// FallbackTexture.cpp — the resident whole-volume level.
#include "voxwall/render/FallbackTexture.h"

#include "voxwall/view/WallPlan.h"

namespace voxwall::render {

LevelData levelData(store::LevelVolume&& v) {
    LevelData d;
    d.level = v.level;
    d.box = v.box;
    d.sampleType = v.sampleType;
    d.samples = std::move(v.data);
    return d;
}

int FallbackTexture::levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget) {
    const uint64_t byByte = byteBudget / sampleBytes(m.sampleType);
    return view::levelForBudget(m.dims, std::min(voxelBudget, byByte), m.levels);
}

FallbackTexture::FallbackTexture(const store::VolumeStore& store, TileBackend& backend,
                                 uint64_t voxelBudget, uint64_t byteBudget) {
    const auto& m = store.manifest();
    auto r = store::readLevelOrCoarser(store, levelFor(m, voxelBudget, byteBudget), m.volumeBox(),
                                       {.maxEdge = backend.maxVolumeEdge()});
    mWarnings = std::move(r.warnings);
    mTimes.loadMs = r.ms;
    mVolume = backend.upload(levelData(std::move(r.volume)), &mTimes.uploadMs);
}

}  // namespace voxwall::render
