#include "voxwall/core/Vec3.h"

#include <gtest/gtest.h>

using namespace voxwall;

TEST(Box3i, IntersectAndVolume) {
    Box3i a{{0, 0, 0}, {10, 10, 10}};
    Box3i b{{5, -3, 8}, {20, 4, 9}};
    EXPECT_EQ(intersect(a, b), (Box3i{{5, 0, 8}, {10, 4, 9}}));
    EXPECT_EQ(intersect(a, b).volume(), 5 * 4 * 1);
    EXPECT_TRUE(intersect(a, Box3i{{10, 0, 0}, {11, 1, 1}}).empty());
}

TEST(Box3i, ToLevelCoversTheBox) {
    Box3i b{{3, 4, 5}, {9, 8, 17}};
    EXPECT_EQ(toLevel(b, 2), (Box3i{{0, 1, 1}, {3, 2, 5}}));
}
