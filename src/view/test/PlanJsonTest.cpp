// PlanJsonTest.cpp — the plan's JSON that `voxwall plan --json` and stats.json share, key for key.
#include "voxwall/view/PlanJson.h"

#include <gtest/gtest.h>

#include "TestManifest.h"

using namespace voxwall;
using namespace voxwall::view;

TEST(PlanJson, TileWithDataAndWithout) {
    EXPECT_EQ(tileJson(2, 1, 3, Box3i{{0, 8, 16}, {32, 40, 48}}, 4096).dump(),
              R"({"box":{"hi":[32,40,48],"lo":[0,8,16]},"col":2,"level":3,"row":1,"voxels":4096})");
    EXPECT_EQ(tileJson(0, 4, std::nullopt, std::nullopt, 0).dump(),
              R"({"box":null,"col":0,"level":null,"row":4,"voxels":0})");
}

TEST(PlanJson, HeadNamesStoreVolumeWallViewAndBudget) {
    const auto m = test::makeManifest({64, 48, 32}, 2, 2);
    ViewParams v;
    const auto j = planHeadJson("some/store", m, "hiperwall", v, 1000, "screen");
    EXPECT_EQ(j.size(), 7u);
    EXPECT_EQ(j["store"], "some/store");
    EXPECT_EQ(j["dims"].dump(), "[64,48,32]");
    EXPECT_EQ(j["levels"], m.levels);
    EXPECT_EQ(j["wall"], "hiperwall");
    EXPECT_EQ(j["view"], v.toJson());
    EXPECT_EQ(j["budget"], 1000u);
    EXPECT_EQ(j["lod"], "screen");
}
