// voxwall/node/LevelVolumes.h — where the store's data meets a render backend: a store's volume
// description, its level volumes as a backend takes them, its empty-space map, and the resident
// fallback volume (the paper's fallback texture: the whole volume at the finest level within a
// budget, loaded once and shown while the view moves, section 5.2). `render` never includes a
// store header; the node engine does this translation.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxwall/node/FrameState.h"
#include "voxwall/render/Channels.h"
#include "voxwall/render/EmptySpaceMap.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/LevelReader.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::node {

/// VolumeInfo of a store: dims, spacing, sample type, channel count, value range of the stored
/// bricks (over every channel).
render::VolumeInfo volumeInfo(const store::Manifest& m);
/// The samples of a store's level volume as a backend takes them (moved, not copied).
render::LevelData levelData(store::LevelVolume&& v);
/// Most cells of a store's empty-space map: a store of more bricks (a grid above 128^3 bricks,
/// depth 8 and more) gets cells of 2^k bricks an edge, the smallest k that keeps it within this
/// (emptySpaceCoarsening), so the map is at most 2^21 cells, 16 MiB a channel (8 bytes a cell)
/// and 2 MiB of visibility, at any depth; exactly a brick a cell at depth 7 and less.
inline constexpr int64_t kMaxEmptySpaceCells = int64_t{1} << 21;
int emptySpaceCoarsening(const store::Manifest& m);
/// Cell value ranges from the store's bricks (a cell per brick, or per cube of 2^k bricks as
/// above, the union of their ranges; unstored bricks read 0; a sharded store's cells take their
/// shard's range, from its shard table).
/// With C > 1 a cell's range is its brick's range over every channel ("min"/"max"), which
/// bounds each channel and the luminance: a backend skips a cell only where no visible channel
/// shows anything in that range (an unstored brick is 0 in every channel).
render::EmptySpaceMap emptySpaceMap(const store::BrickIndex& index);

/// Per channel, the [lo, hi] percentiles (fractions, e.g. 0.005 and 0.995) of the non-zero
/// samples of a level volume (zero is the background of unstored bricks and would dominate).
/// A channel with no non-zero sample gets [0, 1]; one whose percentiles coincide gets [0, hi].
std::vector<std::array<double, 2>> channelPercentiles(const store::LevelVolume& v, double lo,
                                                      double hi);

/// How a store's channels are shown (render/Channels.h), from its manifest:
/// - the interpretation (grey, rgb, rgba, multichannel);
/// - rgb/rgba: the window is the sample type's range for 8-bit data, else [0, the stored maximum];
/// - multichannel: channel c is named as in the manifest, its colour the manifest's #rrggbb
///   as is (c / 255: the colour a channel's brightest voxels show in the picture), its TF
///   render::channelRamp over windows[c] (the fallback's percentiles; the stored range where
///   `windows` is empty), then `overrides`; shown per view.visible; blended per view.blend.
/// Overrides are for multichannel stores and name their channels (the command checks).
render::ChannelSettings channelSettings(const store::Manifest& m,
                                        const std::vector<std::array<double, 2>>& windows,
                                        const ChannelView& view,
                                        const std::vector<ChannelWindow>& overrides);
/// The settings with view's visible channels and blend.
render::ChannelSettings shownAs(render::ChannelSettings s, const ChannelView& view);
/// backend.setChannels, its refusal (a backend that does not draw these channels) naming the
/// store: the one place where render, view and mpirun find out.
void setChannels(render::TileBackend& backend, const render::ChannelSettings& s,
                 const std::filesystem::path& storeDir);

struct LoadTimes {
    double loadMs = 0;    ///< reading and decoding brick prefixes
    double uploadMs = 0;  ///< the backend's copy (a texture upload until the driver is done)
};

class FallbackVolume {
  public:
    /// The level is the finest with at most voxelBudget voxels and byteBudget bytes (the
    /// store's coarsest level if none fits), or coarser where a brick is bad or the volume
    /// exceeds the backend's largest edge (store::readLevelOrCoarser).
    FallbackVolume(const store::VolumeStore& store, render::TileBackend& backend,
                   uint64_t voxelBudget, uint64_t byteBudget = UINT64_MAX);

    const render::TileVolume& volume() const { return *mVolume; }
    int level() const { return mVolume->level(); }
    const LoadTimes& times() const { return mTimes; }
    const std::vector<std::string>& warnings() const { return mWarnings; }
    /// Per channel (C > 1; empty for one channel): the 0.5 and 99.5 % points of the fallback's
    /// non-zero samples (channelPercentiles), the default windows of a multichannel volume.
    const std::vector<std::array<double, 2>>& percentiles() const { return mPercentiles; }

    /// Level chosen for these budgets (what the constructor loads, barring corrupt bricks).
    static int levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget);

  private:
    std::vector<std::string> mWarnings;
    std::vector<std::array<double, 2>> mPercentiles;
    LoadTimes mTimes;
    std::unique_ptr<render::TileVolume> mVolume;
};

}  // namespace voxwall::node
