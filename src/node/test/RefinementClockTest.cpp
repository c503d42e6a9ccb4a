// RefinementClockTest.cpp — the level counter steps on time and readiness, and only finer.
#include "voxwall/node/RefinementClock.h"

#include <gtest/gtest.h>

using voxwall::node::RefinementClock;

TEST(RefinementClock, StartsAtTheFallbackLevel) {
    RefinementClock c(3, 100);
    c.interact(0);
    EXPECT_EQ(c.target(), 3);
    EXPECT_FALSE(c.refined());
}

TEST(RefinementClock, StepsOnlyWhenTheTimerHasRunAndEveryNodeIsReady) {
    RefinementClock c(3, 100);
    c.interact(0);
    c.update(50, true, 0);  // too early
    EXPECT_EQ(c.target(), 3);
    c.update(150, false, 0);  // late enough, but a node is still loading
    EXPECT_EQ(c.target(), 3);
    c.update(160, true, 0);
    EXPECT_EQ(c.target(), 2);
    c.update(200, true, 0);  // the timer restarts at each step
    EXPECT_EQ(c.target(), 2);
    c.update(260, true, 0);
    EXPECT_EQ(c.target(), 1);
}

TEST(RefinementClock, StopsAtTheFinestLevelAnyTileUses) {
    RefinementClock c(4, 0);
    c.interact(0);
    int previous = c.target();
    for (int i = 1; i < 10; ++i) {
        c.update(i, true, 2);
        EXPECT_LE(c.target(), previous);  // only finer
        previous = c.target();
    }
    EXPECT_EQ(c.target(), 2);
    EXPECT_TRUE(c.refined());
}

TEST(RefinementClock, InteractionGoesBackToTheFallback) {
    RefinementClock c(2, 0);
    c.interact(0);
    c.update(1, true, 0);
    c.update(2, true, 0);
    EXPECT_EQ(c.target(), 0);
    EXPECT_TRUE(c.refined());
    c.interact(3);
    EXPECT_EQ(c.target(), 2);
    EXPECT_FALSE(c.refined());
}

TEST(RefinementClock, NoTileWithDataIsRefinedAtOnce) {
    RefinementClock c(3, 0);
    c.interact(0);
    c.update(1, true, INT32_MAX);  // no node draws data: nothing to refine
    EXPECT_EQ(c.target(), 3);
    EXPECT_TRUE(c.refined());
}
