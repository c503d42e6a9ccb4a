// HostfileTest.cpp — hostfiles list the front-end first and one slot per node.
#include "voxwall/cluster/Hostfile.h"

#include <gtest/gtest.h>

#include "voxwall/test/TestData.h"

using namespace voxwall;

TEST(Hostfile, FrontEndFirstThenOneSlotPerNode) {
    const auto wall = wall::Wall::preset("hiperwall");
    const std::string text = cluster::hostfileFor(wall, "frontend");
    EXPECT_EQ(cluster::ranksFor(wall), 26);
    EXPECT_NE(text.find("-np 26"), std::string::npos);
    const size_t first = text.find("frontend slots=1\n");
    ASSERT_NE(first, std::string::npos);
    EXPECT_LT(first, text.find("node00 slots=1\n"));
    EXPECT_NE(text.find("node24 slots=1\n"), std::string::npos);
}

TEST(Hostfile, HostsWithSeveralNodesGetSeveralSlots) {
    auto wall = test::gridWall(4, 1, 32, 20, 1);  // 4 nodes
    for (auto& n : wall.nodes) n.host = "box";
    const std::string text = cluster::hostfileFor(wall, "box");
    EXPECT_NE(text.find("box slots=5\n"), std::string::npos) << text;
}
