// LevelVolumes.cpp — store data for the render backends, and the resident fallback volume.
#include "voxwall/node/LevelVolumes.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

#include "voxwall/view/WallPlan.h"

namespace voxwall::node {

render::VolumeInfo volumeInfo(const store::Manifest& m) {
    render::VolumeInfo info;
    info.dims = m.dims;
    info.spacing = {m.spacing[0], m.spacing[1], m.spacing[2]};
    info.sampleType = m.sampleType;
    info.channels = m.channelCount();
    const uint32_t hi = m.valueMax();
    info.valueRange = {0.0, double(hi > 0 ? hi : sampleMax(m.sampleType))};
    return info;
}

render::LevelData levelData(store::LevelVolume&& v) {
    render::LevelData d;
    d.level = v.level;
    d.box = v.box;
    d.sampleType = v.sampleType;
    d.channels = v.channels;
    d.samples = std::move(v.data);
    return d;
}

int emptySpaceCoarsening(const store::Manifest& m) {
    int s = 0;
    // ceil(ceil(d / b) / 2^k) = ceil(d / (b 2^k)): the cells of 2^k bricks an edge.
    auto cells = [&](int k) { return ceilDiv(m.volumeGrid(), int64_t{1} << k).product(); };
    while (cells(s) > kMaxEmptySpaceCells) ++s;
    return s;
}

render::EmptySpaceMap emptySpaceMap(const store::BrickIndex& index) {
    const store::Manifest& m = index.manifest();
    const int nch = m.channelCount();
    const int s = emptySpaceCoarsening(m);
    render::EmptySpaceMap map(m.dims, m.brickSize * (int64_t{1} << s), nch);
    // Bricks that were not stored read as 0: their range stays [0, 0]. A C > 1 store's records
    // carry each channel's range. A cell of several bricks gets [0, the largest of their
    // maxima]: some of them may be unstored (0), and 0 may be what is drawn.
    const Vec3i grid = map.grid();
    const size_t cells = size_t(grid.product());
    std::vector<uint32_t> hi(s > 0 ? cells * size_t(nch) : 0, 0);
    auto set = [&](Vec3i brick, uint32_t l, uint32_t h, int c) {
        const Vec3i cell{brick.x >> s, brick.y >> s, brick.z >> s};
        if (cell.x >= grid.x || cell.y >= grid.y || cell.z >= grid.z) return;
        if (s == 0) return map.setRange(cell, l, h, c);
        const size_t i =
            size_t((cell.z * grid.y + cell.y) * grid.x + cell.x) * size_t(nch) + size_t(c);
        hi[i] = std::max(hi[i], h);
    };
    for (const auto& b : m.bricks) {
        if (nch == 1) {
            set(b.index, b.minValue, b.maxValue, 0);
            continue;
        }
        const bool ranged =
            b.channelMin.size() == size_t(nch) && b.channelMax.size() == size_t(nch);
        for (int c = 0; c < nch; ++c)  // a record without them (made in code): the brick's range
            set(b.index, ranged ? b.channelMin[size_t(c)] : b.minValue,
                ranged ? b.channelMax[size_t(c)] : b.maxValue, c);
    }
    // A shard's cells get the shard's range over all channels (from the table, no shard index
    // read): empty space is skipped where a whole shard is empty or below what is drawn. One
    // brick of each map cell the shard covers is enough to set it. Where the shard holds fewer
    // bricks than the volume's cells in it, some of its cells were not stored and read as 0:
    // the range then starts at 0 (a TF may draw 0 where it draws nothing of the stored range).
    const int64_t side = int64_t{1} << m.shardDepth();
    const int64_t step = int64_t{1} << std::min(s, m.shardDepth());
    const Vec3i bricks = m.volumeGrid();
    for (const auto& sh : index.shards()) {
        int64_t inVolume = 1;
        for (int a = 0; a < 3; ++a)
            inVolume *= std::clamp<int64_t>(bricks[a] - sh.cell[a] * side, 0, side);
        const uint32_t lo = int64_t(sh.bricks) < inVolume ? 0 : sh.minValue;
        for (int64_t z = 0; z < side; z += step)
            for (int64_t y = 0; y < side; y += step)
                for (int64_t x = 0; x < side; x += step)
                    for (int c = 0; c < nch; ++c)
                        set(sh.cell * side + Vec3i{x, y, z}, lo, sh.maxValue, c);
    }
    if (s > 0)
        for (int64_t z = 0; z < grid.z; ++z)
            for (int64_t y = 0; y < grid.y; ++y)
                for (int64_t x = 0; x < grid.x; ++x)
                    for (int c = 0; c < nch; ++c) {
                        const size_t i =
                            size_t((z * grid.y + y) * grid.x + x) * size_t(nch) + size_t(c);
                        if (hi[i] > 0) map.setRange({x, y, z}, 0, hi[i], c);
                    }
    return map;
}

std::vector<std::array<double, 2>> channelPercentiles(const store::LevelVolume& v, double lo,
                                                      double hi) {
    const size_t nch = size_t(std::max(1, v.channels));
    const size_t bins = size_t(sampleMax(v.sampleType)) + 1;
    const size_t voxels = v.data.size() / (sampleBytes(v.sampleType) * nch);
    std::vector<uint64_t> hist(bins * nch, 0);
    for (size_t i = 0; i < voxels * nch; ++i) {
        uint32_t s = 0;
        if (v.sampleType == SampleType::UInt8) {
            s = uint8_t(v.data[i]);
        } else {
            uint16_t u;
            std::memcpy(&u, &v.data[2 * i], 2);
            s = u;
        }
        ++hist[(i % nch) * bins + s];
    }
    std::vector<std::array<double, 2>> out(nch);
    for (size_t c = 0; c < nch; ++c) {
        const uint64_t* h = hist.data() + c * bins;
        uint64_t n = 0;
        for (size_t b = 1; b < bins; ++b) n += h[b];
        if (n == 0) {
            out[c] = {0, 1};
            continue;
        }
        // The smallest value with at least fraction f of the non-zero samples at or below it.
        auto at = [&](double f) {
            const uint64_t want = std::max<uint64_t>(1, uint64_t(std::ceil(f * double(n))));
            uint64_t sum = 0;
            for (size_t b = 1; b < bins; ++b)
                if ((sum += h[b]) >= want) return double(b);
            return double(bins - 1);
        };
        const double a = at(lo), b = at(hi);
        out[c] = b > a ? std::array<double, 2>{a, b} : std::array<double, 2>{0, b};
    }
    return out;
}

render::ChannelSettings channelSettings(const store::Manifest& m,
                                        const std::vector<std::array<double, 2>>& windows,
                                        const ChannelView& view,
                                        const std::vector<ChannelWindow>& overrides) {
    render::ChannelSettings s;
    s.interpretation = m.interpretation;
    s.blend = view.blend;
    const int nch = m.channelCount();
    const uint32_t stored = m.valueMax();
    const double top = double(stored > 0 ? stored : sampleMax(m.sampleType));
    if (s.interpretation == render::Interpretation::Rgb ||
        s.interpretation == render::Interpretation::Rgba)
        s.window = {0, m.sampleType == SampleType::UInt8 ? 255.0 : top};
    if (s.interpretation != render::Interpretation::Multichannel) {
        VOXWALL_CHECK(overrides.empty());  // the command refuses them for other stores
        return s;
    }
    for (int c = 0; c < nch; ++c) {
        const auto& sc = m.channels[size_t(c)];
        render::ChannelStyle st;
        st.name = sc.name;
        st.colour = {sc.colour[0] / 255.0f, sc.colour[1] / 255.0f, sc.colour[2] / 255.0f};
        st.tf = render::channelRamp(st.colour, sc.name);
        std::array<double, 2> w =
            size_t(c) < windows.size() ? windows[size_t(c)] : std::array<double, 2>{0, top};
        for (const auto& o : overrides)
            if (o.channel == c) w = {o.lo, o.hi};
        st.tf.setWindow(w[0], w[1]);
        st.visible = view.shown(c);
        s.channels.push_back(std::move(st));
    }
    for (const auto& o : overrides) VOXWALL_CHECK(o.channel >= 0 && o.channel < nch);
    return s;
}

render::ChannelSettings shownAs(render::ChannelSettings s, const ChannelView& view) {
    s.blend = view.blend;
    for (size_t c = 0; c < s.channels.size(); ++c) s.channels[c].visible = view.shown(int(c));
    return s;
}

void setChannels(render::TileBackend& backend, const render::ChannelSettings& s,
                 const std::filesystem::path& storeDir) {
    try {
        backend.setChannels(s);
    } catch (const ValueError& e) {
        throw ValueError(fmt::format("{}: {}", storeDir.string(), e.what()));
    }
}

int FallbackVolume::levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget) {
    const uint64_t byByte = byteBudget / m.voxelBytes();  // C samples per voxel
    return view::levelForBudget(m.dims, std::min(voxelBudget, byByte), m.maxLevel());
}

FallbackVolume::FallbackVolume(const store::VolumeStore& store, render::TileBackend& backend,
                               uint64_t voxelBudget, uint64_t byteBudget) {
    const auto& m = store.manifest();
    auto r = store::readLevelOrCoarser(store, levelFor(m, voxelBudget, byteBudget), m.volumeBox(),
                                       {.maxEdge = backend.maxVolumeEdge()});
    mWarnings = std::move(r.warnings);
    mTimes.loadMs = r.ms;
    if (m.channelCount() > 1) mPercentiles = channelPercentiles(r.volume, 0.005, 0.995);
    mVolume = backend.upload(levelData(std::move(r.volume)), &mTimes.uploadMs);
}

}  // namespace voxwall::node
