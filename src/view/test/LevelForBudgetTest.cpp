// levelForBudget: the paper's loop with the store's ceil rule for level dims.
#include "voxwall/view/WallPlan.h"

#include <gtest/gtest.h>

using namespace voxwall;
using namespace voxwall::view;

TEST(LevelForBudget, PapersExamples) {
    EXPECT_EQ(levelForBudget({256, 256, 256}, 1 << 24, 4), 0);  // 2^24 fits exactly
    EXPECT_EQ(levelForBudget({257, 256, 256}, 1 << 24, 4), 1);
    EXPECT_EQ(levelForBudget({512, 512, 512}, 1 << 24, 4), 1);
    EXPECT_EQ(levelForBudget({2048, 2048, 2048}, 1 << 24, 2), 2);  // clamped: still too big
}

TEST(LevelForBudget, UsesCeilDims) {
    // 5x5x5 at level 1 is 3x3x3 = 27 voxels (not 2.5^3).
    EXPECT_EQ(levelForBudget({5, 5, 5}, 27, 3), 1);
    EXPECT_EQ(levelForBudget({5, 5, 5}, 26, 3), 2);
}

TEST(LevelForBudget, FitsAndNextFinerDoesNot) {
    for (int64_t x : {1, 7, 64, 100, 333})
        for (int64_t z : {1, 9, 128, 1000})
            for (uint64_t budget : {1ull, 100ull, 4096ull, 1ull << 20}) {
                const Vec3i size{x, 50, z};
                const int k = levelForBudget(size, budget, 10);
                const auto at = [&](int l) {
                    return uint64_t(ceilDiv(size, int64_t{1} << l).product());
                };
                if (k < 10) {
                    EXPECT_LE(at(k), budget);
                }
                if (k > 0) {
                    EXPECT_GT(at(k - 1), budget);
                }
            }
}
