// RefinementClockTest.cpp — the level counter steps on time and readiness, and only finer.
#include "voxwall/node/RefinementClock.h"

#include <gtest/gtest.h>

using voxwall::node::RefinementClock;

namespace {

/// A clock from `fallback` stepping every `stepMs`, interacted with at time 0.
RefinementClock started(int fallback, double stepMs) {
    RefinementClock c(fallback, stepMs);
    c.interact(0);
    return c;
}

/// Whether the clock's target is `target` and it says `refined`.
::testing::AssertionResult at(const RefinementClock& c, int target, bool refined) {
    if (c.target() == target && c.refined() == refined) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "target " << c.target() << ", refined " << c.refined()
                                         << "; expected " << target << ", " << refined;
}

}  // namespace

TEST(RefinementClock, StartsAtTheFallbackLevel) {
    EXPECT_TRUE(at(started(3, 100), 3, false));
}

TEST(RefinementClock, StepsOnlyWhenTheTimerHasRunAndEveryNodeIsReady) {
    RefinementClock c = started(3, 100);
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
    RefinementClock c = started(4, 0);
    int previous = c.target();
    for (int i = 1; i < 10; ++i) {
        c.update(i, true, 2);
        EXPECT_LE(c.target(), previous);  // only finer
        previous = c.target();
    }
    EXPECT_TRUE(at(c, 2, true));
}

TEST(RefinementClock, InteractionGoesBackToTheFallback) {
    RefinementClock c = started(2, 0);
    c.update(1, true, 0);
    c.update(2, true, 0);
    EXPECT_TRUE(at(c, 0, true));
    c.interact(3);
    EXPECT_TRUE(at(c, 2, false));
}

TEST(RefinementClock, NoTileWithDataIsRefinedAtOnce) {
    RefinementClock c = started(3, 0);
    c.update(1, true, INT32_MAX);  // no node draws data: nothing to refine
    EXPECT_TRUE(at(c, 3, true));
}
