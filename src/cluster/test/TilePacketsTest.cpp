// TilePacketsTest.cpp — a node's tiles and statistics survive the message exactly.
#include "../TilePackets.h"

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::cluster;

TEST(TilePackets, RoundTripTilesAndNodeStats) {
    std::vector<node::TilePacket> tiles(2);
    for (int i = 0; i < 2; ++i) {
        auto& f = tiles[size_t(i)].frame;
        f.col = i;
        f.row = 1;
        f.level = i == 0 ? std::optional<int>(2) : std::nullopt;
        f.fallback = i == 1;
        f.finest = i == 0;
        f.box = Box3i{{1, 2, 3}, {4, 5, 6 + i}};
        f.voxels = 123 + i;
        f.loadMs = 1.5;
        f.warnings = {i == 0 ? "bad brick 0" : "bad brick 1"};
        f.image = render::Image(3 + i, 2, {uint8_t(10 * i), 20, 30, 255});
        tiles[size_t(i)].width = 30;
        tiles[size_t(i)].height = 20;
    }
    node::NodeStats st;
    st.refine = {1000, 10, 2, 7, 3};
    st.prefetch = {500, 5, 0, 0, 5};
    st.cacheBytes = 4096;
    st.cacheLimit = 1 << 20;
    st.evictions = 1;
    st.refineSteps = 3;
    st.prefetching = true;
    const node::FrameTiles got = unpackTiles(packTiles(tiles, st), 4, "node07");
    ASSERT_EQ(got.tiles.size(), 2u);
    for (size_t i = 0; i < 2; ++i) {
        const auto &a = tiles[i].frame, &b = got.tiles[i].frame;
        EXPECT_EQ(got.tiles[i].rank, 4);
        EXPECT_EQ(got.tiles[i].host, "node07");
        EXPECT_EQ(got.tiles[i].width, 30);
        EXPECT_EQ(b.col, a.col);
        EXPECT_EQ(b.level, a.level);
        EXPECT_EQ(b.fallback, a.fallback);
        EXPECT_EQ(b.finest, a.finest);
        EXPECT_EQ(b.box, a.box);
        EXPECT_EQ(b.voxels, a.voxels);
        EXPECT_EQ(b.warnings, a.warnings);
        EXPECT_EQ(b.image.width, a.image.width);
        EXPECT_TRUE(b.image.rgba == a.image.rgba);
    }
    EXPECT_EQ(got.nodes.refine.bytesRead, 1000u);
    EXPECT_EQ(got.nodes.refine.cacheMisses, 3u);
    EXPECT_EQ(got.nodes.prefetch.bytesRead, 500u);
    EXPECT_EQ(got.nodes.cacheBytes, 4096u);
    EXPECT_EQ(got.nodes.cacheLimit, 1u << 20);
    EXPECT_EQ(got.nodes.evictions, 1u);
    EXPECT_EQ(got.nodes.refineSteps, 3);
    EXPECT_FALSE(got.nodes.loading);
    EXPECT_TRUE(got.nodes.prefetching);

    // Summing two nodes: bytes add up, states are "any".
    node::NodeStats sum = got.nodes;
    node::NodeStats other;
    other.refine.bytesRead = 24;
    other.loading = true;
    node::addNodeStats(sum, other);
    EXPECT_EQ(sum.refine.bytesRead, 1024u);
    EXPECT_TRUE(sum.loading && sum.prefetching);
}

TEST(TilePackets, ShortOrMalformedIsAFormatErrorNamingTheRank) {
    std::string cut = packTiles({}, node::NodeStats{});
    cut.resize(cut.size() - 3);
    for (const std::string& bad : {std::string("ab"), cut, std::string("\x05\0\0\0[1,2]", 9)}) {
        try {
            unpackTiles(bad, 2, "nodeX");
            ADD_FAILURE() << "accepted a bad packet";
        } catch (const FormatError& e) {
            EXPECT_NE(std::string(e.what()).find("rank 2 (host nodeX)"), std::string::npos)
                << e.what();
        }
    }
}
