// HudTest.cpp — a tile's label and loading state as the HUD and the remote's /api/state show
// them (hud::tileState).
#include <gtest/gtest.h>

#include "../Hud.h"

namespace voxwall::viewer::hud {
namespace {

TEST(Hud, AFallbackThatIsTheFinestATileCanHaveIsItsLevel) {
    // level, fallback, finest, refining, target -> label, fallback, loading
    struct Case {
        std::optional<int> level;
        bool fallback, finest, refining;
        int target;
        std::string label;
        bool shownAsFallback, loading;
    };
    const Case cases[] = {
        {std::nullopt, false, false, true, 2, "NO DATA", false, false},
        {3, true, false, false, 3, "FALLBACK", true, false},  // moving: a finer level to come
        {3, true, false, true, 3, "FALLBACK", true, true},    // still, refining from it
        {0, true, true, true, 0, "L0", false, false},         // the fallback is level 0
        {3, true, true, true, 2, "L3", false, false},         // the tile's budget level is 3
        {2, false, false, true, 2, "L2", false, true},        // at the target, the next coming
        {2, false, true, true, 1, "L2", false, false},        // at its budget level: done
        {2, false, false, false, 2, "L2", false, false},      // refined
    };
    for (const Case& c : cases) {
        const TileState s = tileState(c.level, c.fallback, c.finest, c.refining, c.target);
        EXPECT_EQ(s.label, c.label) << c.label;
        EXPECT_EQ(s.fallback, c.shownAsFallback) << c.label;
        EXPECT_EQ(s.loading, c.loading) << c.label;
    }
}

}  // namespace
}  // namespace voxwall::viewer::hud
