// InteractionTest.cpp — events to view changes: a drag rotates and starts an interaction, the
// release ends it at once, a wheel notch only after the settle time; keys cycle and toggle.
#include "voxwall/viewer/Interaction.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace voxwall;
using namespace voxwall::viewer;

namespace {

InputEvent ev(InputEvent::Kind k, glm::dvec2 pos = {0.5, 0.5}) {
    InputEvent e;
    e.kind = k;
    e.pos = pos;
    return e;
}

InputEvent key(char c) {
    InputEvent e;
    e.kind = InputEvent::Kind::Key;
    e.key = c;
    return e;
}

Interaction make() {
    view::ViewParams v;
    v.zoom = 2;
    return Interaction(v, render::RenderParams{}, "hot", 150, true, false);
}

}  // namespace

TEST(Interaction, ADragRotatesAndTheReleaseSettlesAtOnce) {
    Interaction in = make();
    using K = InputEvent::Kind;
    EXPECT_FALSE(in.apply(ev(K::Press, {0.5, 0.5}), 0, 1.6, 0).view);
    EXPECT_TRUE(in.dragging);
    const auto c = in.apply(ev(K::Move, {0.6, 0.5}), 10, 1.6, 1);
    EXPECT_TRUE(c.began);
    EXPECT_TRUE(c.view);
    EXPECT_TRUE(in.interacting);
    // A horizontal drag turns about the vertical axis.
    EXPECT_GT(std::abs(in.view.rotateDeg.y), 1.0);
    EXPECT_NEAR(in.view.rotateDeg.x, 0, 1e-9);
    EXPECT_FALSE(in.apply(ev(K::Move, {0.7, 0.5}), 20, 1.6, 2).began);  // still the same one
    EXPECT_FALSE(in.settled(1000));                                     // the button is held
    in.apply(ev(K::Release, {0.7, 0.5}), 30, 1.6, 3);
    EXPECT_TRUE(in.settled(30));  // released after moving: refine now
    in.refining();
    EXPECT_FALSE(in.interacting);
    EXPECT_FALSE(in.settled(10000));
}

TEST(Interaction, RightDragPansAndTheWheelZoomsThenSettles) {
    Interaction in = make();
    using K = InputEvent::Kind;
    in.apply(
        [] {
            auto e = ev(K::Press, {0.5, 0.5});
            e.button = InputEvent::Button::Right;
            return e;
        }(),
        0, 1.6, 0);
    in.apply(ev(K::Move, {0.6, 0.4}), 5, 1.6, 0);
    in.apply(ev(K::Release, {0.6, 0.4}), 6, 1.6, 0);
    EXPECT_NEAR(in.view.pan.x, 0.1, 1e-12);
    EXPECT_NEAR(in.view.pan.y, 0.1, 1e-12);  // y up
    in.refining();
    InputEvent w;
    w.kind = K::Wheel;
    w.wheel = 2;
    EXPECT_TRUE(in.apply(w, 100, 1.6, 0).began);
    EXPECT_NEAR(in.view.zoom, 2 * 1.15 * 1.15, 1e-12);
    EXPECT_FALSE(in.settled(200));  // 100 ms after the notch
    EXPECT_TRUE(in.settled(250));   // settleMs = 150
}

TEST(Interaction, KeysCycleToggleResetAndQuit) {
    Interaction in = make();
    EXPECT_EQ(in.tfName(), "hot");
    const auto names = in.tfNames;
    auto c = in.apply(key('t'), 0, 1, 0);
    EXPECT_TRUE(c.tf && c.key);
    EXPECT_NE(in.tfName(), "hot");
    for (size_t i = 1; i < names.size(); ++i) in.apply(key('t'), 0, 1, 0);
    EXPECT_EQ(in.tfName(), "hot");  // full cycle
    EXPECT_TRUE(in.apply(key('m'), 0, 1, 0).params);
    EXPECT_EQ(in.params.method, render::Method::Slice);
    in.apply(key('o'), 0, 1, 0);
    EXPECT_EQ(in.params.mode, render::Mode::Mip);
    in.apply(key('o'), 0, 1, 0);
    EXPECT_EQ(in.params.mode, render::Mode::Iso);
    EXPECT_TRUE(in.apply(key('l'), 0, 1, 0).display);
    EXPECT_TRUE(in.levelOverlay);
    in.apply(key('h'), 0, 1, 0);
    EXPECT_FALSE(in.hud);
    in.apply(key('s'), 0, 1, 42);
    ASSERT_EQ(in.screenshots.size(), 1u);
    EXPECT_EQ(in.screenshots[0].first, "voxwall-view-0042.png");
    in.view.zoom = 7;
    c = in.apply(key('r'), 500, 1, 0);
    EXPECT_TRUE(c.view);
    EXPECT_EQ(in.view.zoom, 2);
    EXPECT_TRUE(in.settled(500));  // a reset is a finished interaction
    EXPECT_FALSE(in.apply(key('x'), 0, 1, 0).key);
    in.apply(key('q'), 0, 1, 0);
    EXPECT_TRUE(in.quit);
    EXPECT_EQ(in.keyState('m')["method"], "slice");
}

TEST(Interaction, ATransferFunctionFileComesFirstInTheCycle) {
    Interaction in(view::ViewParams{}, render::RenderParams{}, "/data/my.tf.json", 150, true,
                   false);
    EXPECT_EQ(in.tfName(), "/data/my.tf.json");
    EXPECT_EQ(in.tfIndex, 0u);
    in.apply(key('t'), 0, 1, 0);
    EXPECT_NE(in.tfName(), "/data/my.tf.json");
}
