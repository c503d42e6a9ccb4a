// RefinementClock: level order, the timer, each tile stopping at its budget level.
#include <gtest/gtest.h>

#include <vector>

#include "voxwall/viewer/RefinementClock.h"

using voxwall::viewer::RefinementClock;

TEST(RefinementClock, StepsFromStartToFinestOnTheTimer) {
    RefinementClock c(100);
    c.start(3, 0, 1000);
    EXPECT_TRUE(c.showingFallback());
    EXPECT_TRUE(c.due(1000));  // the first level at once
    std::vector<int> shown;
    double t = 1000;
    while (!c.done()) {
        ASSERT_TRUE(c.due(t));
        c.switched(t);
        shown.push_back(c.shownLevel());
        EXPECT_FALSE(c.due(t + 99));
        t += 100;
    }
    EXPECT_EQ(shown, (std::vector<int>{3, 2, 1, 0}));
    EXPECT_EQ(c.nextLevel(), -1);
    EXPECT_FALSE(c.due(t + 1e6));
}

TEST(RefinementClock, StopReturnsToTheFallback) {
    RefinementClock c(50);
    c.start(2, 1, 0);
    c.switched(0);
    EXPECT_EQ(c.shownLevel(), 2);
    c.stop();
    EXPECT_FALSE(c.active());
    EXPECT_TRUE(c.showingFallback());
    EXPECT_EQ(c.nextLevel(), -1);
}

TEST(RefinementClock, StartAndTileLevels) {
    // One finer than the fallback, never finer than the finest tile.
    EXPECT_EQ(RefinementClock::startLevel(3, 0), 2);
    EXPECT_EQ(RefinementClock::startLevel(3, 2), 2);
    EXPECT_EQ(RefinementClock::startLevel(3, 4), 4);
    EXPECT_EQ(RefinementClock::startLevel(0, 0), 0);
    // A tile stops at its budget level while the target goes on.
    EXPECT_EQ(RefinementClock::tileLevel(2, 1), 2);
    EXPECT_EQ(RefinementClock::tileLevel(0, 1), 1);
}

TEST(RefinementClock, SingleLevel) {
    RefinementClock c(100);
    c.start(0, 0, 0);
    EXPECT_FALSE(c.done());
    c.switched(0);
    EXPECT_TRUE(c.done());
    EXPECT_EQ(c.shownLevel(), 0);
}
