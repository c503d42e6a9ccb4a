// TileLoader: levels in order with each tile stopping at its budget level, the same samples
// as readBox, the next level's detail only, the cache used once warm, prefetch, cancel.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>

#include "voxwall/io/MemoryReader.h"
#include "voxwall/io/Phantom.h"
#include "voxwall/node/TileLoader.h"
#include "voxwall/store/Converter.h"

namespace fs = std::filesystem;
using namespace voxwall;
using node::LevelBatch;
using node::TileLoader;
using node::TileRequest;

namespace {

struct PhantomStore {
    fs::path dir;
    PhantomStore(int size, int depth) {
        dir = fs::temp_directory_path() / fmt::format("voxwall-loader-{}-{}", ::getpid(), size);
        fs::remove_all(dir);
        auto reader = io::sheppLogan3D({size, size, size});
        store::ConvertOptions o;
        o.depth = depth;
        o.levels = 3;
        o.quiet = true;
        store::convertVolume(*reader, dir, o);
    }
    ~PhantomStore() { fs::remove_all(dir); }
};

/// 48^3 in 16^3 bricks.
const PhantomStore& phantom() {
    static PhantomStore s(48, 2);
    return s;
}

/// 64^3 in 8^3 bricks: enough bricks for a hull around a tile to matter.
const PhantomStore& finePhantom() {
    static PhantomStore s(64, 3);
    return s;
}

LevelBatch waitFor(TileLoader& l) {
    for (int i = 0; i < 2000; ++i) {
        l.rethrow();
        if (auto b = l.take()) return std::move(*b);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    throw std::runtime_error("no batch");
}

void waitIdle(TileLoader& l) {
    for (int i = 0; i < 2000 && l.state() != TileLoader::State::Idle; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    l.rethrow();
}

/// The prefetch tests' tile (a 16^3 box in the middle of finePhantom) loaded from level 3 to 0,
/// then the prefetch that follows: its report.
std::optional<node::PrefetchReport> loadAndPrefetch(TileLoader& l) {
    l.start({{0, 0, Box3i{{24, 24, 24}, {40, 40, 40}}, 0}}, 3);
    for (int k = 3; k >= 0; --k) waitFor(l);
    waitIdle(l);
    return l.takePrefetchReport();
}

std::vector<TileRequest> twoTiles() {
    return {{0, 0, Box3i{{0, 0, 0}, {32, 48, 48}}, 0}, {1, 0, Box3i{{16, 0, 0}, {48, 48, 48}}, 1}};
}

}  // namespace

TEST(TileLoader, RefinesInOrderAndMatchesReadBox) {
    store::VolumeStore s(phantom().dir);
    TileLoader l(s, nullptr, false);
    l.start(twoTiles(), 3);
    std::vector<int> levels;
    std::vector<std::vector<int>> tileLevels;
    for (int k = 3; k >= 0; --k) {
        LevelBatch b = waitFor(l);
        levels.push_back(b.level);
        tileLevels.push_back(b.tileLevels);
        for (size_t i = 0; i < b.tiles.size(); ++i) {
            if (!b.tiles[i]) continue;
            const TileRequest req = twoTiles()[i];
            const auto expected = s.readBox(
                b.tileLevels[i], store::widenBox(req.box, b.tileLevels[i], s.manifest().dims));
            EXPECT_EQ(b.tiles[i]->box, expected.box);
            EXPECT_TRUE(b.tiles[i]->data == expected.data) << "level " << b.tileLevels[i];
        }
        // Tile 1 stops at level 1: unchanged at level 0.
        if (b.level == 0) {
            EXPECT_FALSE(b.tiles[1].has_value());
        }
    }
    EXPECT_EQ(levels, (std::vector<int>{3, 2, 1, 0}));
    EXPECT_EQ(tileLevels.back(), (std::vector<int>{0, 1}));
}

TEST(TileLoader, ReadsOnlyTheNextDetail) {
    store::VolumeStore s(phantom().dir);
    TileLoader l(s, nullptr, false);
    const std::vector<TileRequest> one{{0, 0, s.manifest().volumeBox(), 0}};
    l.start(one, 3);
    uint64_t total = 0;
    for (int k = 3; k >= 0; --k) total += waitFor(l).stats.bytesRead;
    // Exactly the level-0 prefix of every brick, once (ProgressiveBox's promise).
    uint64_t full = 0;
    for (const auto& b : s.manifest().bricks) full += b.prefixBytes[0];
    EXPECT_EQ(total, full);
}

TEST(TileLoader, RefinementFillsTheCache) {
    store::VolumeStore s(phantom().dir);
    TileLoader l(s, std::make_shared<store::BrickCache>(uint64_t{64} << 20), false);
    uint64_t first = 0, second = 0;
    int cached = 0;
    l.start(twoTiles(), 3);
    for (int k = 3; k >= 0; --k) {
        auto b = waitFor(l);
        first += b.stats.bytesRead;
        cached += b.cachedBricks;
    }
    EXPECT_GT(cached, 0);
    // The same tiles again (the same view after a reset): every level from RAM, identical samples.
    l.start(twoTiles(), 3);
    int fromCache = 0;
    for (int k = 3; k >= 0; --k) {
        auto b = waitFor(l);
        second += b.stats.bytesRead;
        fromCache += b.fromCache;
        EXPECT_EQ(b.progressive, 0);
        for (size_t i = 0; i < b.tiles.size(); ++i) {
            if (!b.tiles[i]) continue;
            const TileRequest req = twoTiles()[i];
            store::VolumeStore plain(phantom().dir);
            const auto expected = plain.readBox(
                b.tileLevels[i], store::widenBox(req.box, b.tileLevels[i], s.manifest().dims));
            EXPECT_TRUE(b.tiles[i]->data == expected.data) << "level " << b.tileLevels[i];
        }
    }
    EXPECT_GT(first, 0u);
    EXPECT_EQ(second, 0u);
    EXPECT_GT(fromCache, 0);
}

TEST(TileLoader, PrefetchReadsTheHullSoAPanIsFree) {
    store::VolumeStore s(finePhantom().dir);
    TileLoader l(s, std::make_shared<store::BrickCache>(uint64_t{64} << 20), true);
    auto report = loadAndPrefetch(l);
    ASSERT_TRUE(report);
    EXPECT_GT(report->boxes, 0);
    EXPECT_GT(report->stats.bytesRead, 0u);
    EXPECT_FALSE(report->cacheFull);
    // Moved by one brick: inside the hull, nothing to read.
    const std::vector<TileRequest> moved{{0, 0, Box3i{{32, 24, 24}, {48, 40, 40}}, 0}};
    l.start(moved, 3);
    uint64_t bytes = 0;
    for (int k = 3; k >= 0; --k) bytes += waitFor(l).stats.bytesRead;
    EXPECT_EQ(bytes, 0u);
}

TEST(TileLoader, PrefetchStopsBeforeEvicting) {
    store::VolumeStore s(finePhantom().dir);
    // Room for the tile's own 64 bricks at every level (585 bytes each), not for its hull.
    TileLoader l(s, std::make_shared<store::BrickCache>(40000), true);
    auto report = loadAndPrefetch(l);
    ASSERT_TRUE(report);
    EXPECT_TRUE(report->cacheFull);
    EXPECT_EQ(report->evictions, 0u);
    EXPECT_LE(l.cache()->stats().bytesCached, 40000u);
}

TEST(TileLoader, CancelDropsOldBatches) {
    store::VolumeStore s(phantom().dir);
    TileLoader l(s, nullptr, false);
    l.start(twoTiles(), 3);
    waitFor(l);
    l.cancel();
    EXPECT_FALSE(l.take().has_value());
    const uint64_t g = l.start(twoTiles(), 2);
    const auto b = waitFor(l);
    EXPECT_EQ(b.generation, g);
    EXPECT_EQ(b.level, 2);
}

TEST(TileLoader, ACorruptBrickGivesACoarserLevelAndAWarning) {
    const fs::path dir =
        fs::temp_directory_path() / fmt::format("voxwall-viewer-corrupt-{}", ::getpid());
    fs::remove_all(dir);
    fs::copy(phantom().dir, dir, fs::copy_options::recursive);
    store::VolumeStore s(dir);
    // Garble the level-0 detail chunk (the end of the file) of the biggest brick.
    const auto& bricks = s.manifest().bricks;
    const auto big = std::max_element(
        bricks.begin(), bricks.end(),
        [](const auto& a, const auto& b) { return a.fileBytes() < b.fileBytes(); });
    fs::path file;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().stem() == big->path) file = e.path();
    ASSERT_FALSE(file.empty());
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        const uint64_t chunk = big->prefixBytes[0] - big->prefixBytes[1];
        f.seekp(std::streamoff(big->prefixBytes[1]));
        const std::string junk(chunk, char(0x5a));
        f.write(junk.data(), std::streamsize(junk.size()));
    }
    TileLoader l(s, nullptr, false);
    const std::vector<TileRequest> one{{0, 0, s.manifest().volumeBox(), 0}};
    l.start(one, 2);
    std::vector<int> shown;
    std::vector<std::string> warnings;
    for (int k = 2; k >= 0; --k) {
        auto b = waitFor(l);
        shown.push_back(b.tileLevels[0]);
        warnings.insert(warnings.end(), b.warnings.begin(), b.warnings.end());
    }
    EXPECT_EQ(shown, (std::vector<int>{2, 1, 1}));
    ASSERT_FALSE(warnings.empty());
    EXPECT_NE(warnings.front().find(big->path), std::string::npos) << warnings.front();
    fs::remove_all(dir);
}

TEST(TileLoader, CropMatchesTheSubBox) {
    store::LevelVolume v;
    v.box = {{0, 0, 0}, {4, 3, 2}};
    v.data.resize(24);
    for (size_t i = 0; i < 24; ++i) v.data[i] = std::byte(i);
    const auto c = TileLoader::crop(v, {{1, 1, 1}, {3, 3, 2}});
    ASSERT_EQ(c.data.size(), 4u);
    EXPECT_EQ(int(c.data[0]), 12 + 4 + 1);
    EXPECT_EQ(int(c.data[3]), 12 + 8 + 2);
}

TEST(TileLoader, WaitBlocksForEachLevelWithPerTileTimesAndWarnings) {
    store::VolumeStore s(phantom().dir);
    TileLoader l(s, nullptr, false);
    l.start(twoTiles(), 2);
    for (int k = 2; k >= 0; --k) {
        const LevelBatch b = l.wait();  // no polling: the worker wakes us
        EXPECT_EQ(b.level, k);
        ASSERT_EQ(b.tileMs.size(), 2u);
        ASSERT_EQ(b.tileWarnings.size(), 2u);
        for (size_t i = 0; i < 2; ++i) {
            EXPECT_EQ(b.tiles[i].has_value(), b.tileMs[i] > 0) << "level " << k << " tile " << i;
            EXPECT_TRUE(b.tileWarnings[i].empty());
        }
    }
    EXPECT_TRUE(l.take() == std::nullopt);
}

// A 3-channel store through the loader: the levels refine progressively, fill the
// cache (every channel of each brick) and come back from it equal to readBox, all channels.
TEST(TileLoader, ThreeChannelsRefineAndComeBackFromTheCache) {
    const fs::path dir =
        fs::temp_directory_path() / fmt::format("voxwall-loader-3ch-{}", ::getpid());
    fs::remove_all(dir);
    {
        const Vec3i d{48, 48, 48};
        std::vector<std::byte> data(size_t(d.product()) * 3);
        for (size_t i = 0; i < data.size(); ++i)
            data[i] =
                std::byte(uint8_t((i % 3) * 60 + (i / 3) % 37 + ((i / 3 / 48) % 48 > 20 ? 80 : 0)));
        io::VolumeInfo info;
        info.dims = d;
        info.format = "memory";
        info.interpretation = io::Interpretation::Multichannel;
        info.channels = io::defaultChannels(3, io::Interpretation::Multichannel);
        io::MemoryReader reader(info, std::move(data));
        store::ConvertOptions o;
        o.depth = 2;
        o.levels = 3;
        o.quiet = true;
        store::convertVolume(reader, dir, o);
    }
    store::VolumeStore s(dir);
    store::VolumeStore plain(dir);
    TileLoader l(s, std::make_shared<store::BrickCache>(uint64_t{64} << 20), false);
    for (int pass = 0; pass < 2; ++pass) {
        l.start(twoTiles(), 3);
        int fromCache = 0;
        for (int k = 3; k >= 0; --k) {
            auto b = waitFor(l);
            fromCache += b.fromCache;
            for (size_t i = 0; i < b.tiles.size(); ++i) {
                if (!b.tiles[i]) continue;
                const TileRequest req = twoTiles()[i];
                const auto expected = plain.readBox(
                    b.tileLevels[i], store::widenBox(req.box, b.tileLevels[i], s.manifest().dims));
                EXPECT_EQ(b.tiles[i]->channels, 3);
                EXPECT_TRUE(b.tiles[i]->data == expected.data)
                    << "pass " << pass << " level " << b.tileLevels[i];
            }
        }
        if (pass == 1) {
            EXPECT_GT(fromCache, 0);
        }
    }
    fs::remove_all(dir);
}

TEST(TileLoader, CropKeepsEveryChannel) {
    store::LevelVolume v;
    v.box = {{0, 0, 0}, {4, 3, 2}};
    v.channels = 2;
    v.data.resize(48);
    for (size_t i = 0; i < 48; ++i) v.data[i] = std::byte(i);
    const auto c = TileLoader::crop(v, {{1, 1, 1}, {3, 3, 2}});
    EXPECT_EQ(c.channels, 2);
    ASSERT_EQ(c.data.size(), 8u);
    EXPECT_EQ(int(c.data[0]), 2 * (12 + 4 + 1));
    EXPECT_EQ(int(c.data[1]), 2 * (12 + 4 + 1) + 1);
    EXPECT_EQ(int(c.data[7]), 2 * (12 + 8 + 2) + 1);
}
