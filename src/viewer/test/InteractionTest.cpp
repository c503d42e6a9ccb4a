// InteractionTest.cpp — events to view changes: a drag rotates and starts an interaction, the
// release ends it at once, a wheel notch only after the settle time; keys cycle and toggle.
#include "voxwall/viewer/Interaction.h"

#include <gtest/gtest.h>

#include <cmath>

#include "voxwall/viewer/InputScript.h"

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

// Scripted channel keys on a 3-channel multichannel store: 1-9 toggle (and make active), C
// cycles the active channel, V toggles it, B switches the blend; a key past the channel count
// and the channel keys on a store without channels do nothing.
TEST(Interaction, ScriptedChannelKeysToggleCycleAndBlend) {
    auto script = InputScript::fromJson(nlohmann::json::parse(R"({"events": [
        {"type": "key", "key": "2"}, {"type": "key", "key": "c"}, {"type": "key", "key": "v"},
        {"type": "key", "key": "b"}, {"type": "key", "key": "4"}, {"type": "key", "key": "2"}]})"),
                                        "test");
    Interaction in = make();
    in.channelCount = 3;
    InputScript::Status st;
    std::vector<InputEvent> events;
    for (int f = 0; f < 20 && !script.finished(); ++f) {
        auto e = script.poll(0.01 * f, st);
        events.insert(events.end(), e.begin(), e.end());
    }
    ASSERT_EQ(events.size(), 6u);
    auto apply = [&](size_t i) { return in.apply(events[i], 0, 1, 0); };
    auto c = apply(0);  // '2': channel 1 off, active
    EXPECT_TRUE(c.channels && c.key);
    EXPECT_EQ(in.channels.visible & 0b111u, 0b101u);
    EXPECT_EQ(in.channels.active, 1);
    EXPECT_TRUE(apply(1).channels);  // 'c': channel 2 active
    EXPECT_EQ(in.channels.active, 2);
    apply(2);  // 'v': channel 2 off
    EXPECT_EQ(in.channels.visible & 0b111u, 0b001u);
    apply(3);  // 'b'
    EXPECT_EQ(in.channels.blend, render::ChannelBlend::Max);
    c = apply(4);  // '4': there is no channel 3
    EXPECT_FALSE(c.channels || c.key);
    apply(5);  // '2': channel 1 on again
    EXPECT_EQ(in.channels.visible & 0b111u, 0b011u);
    const auto state = in.keyState('2');
    EXPECT_EQ(state["channels"], nlohmann::json({0, 1}));
    EXPECT_EQ(state["active"], 1);
    EXPECT_EQ(state["blend"], "max");
    for (int i = 0; i < 3; ++i) apply(1);  // 'c' three times: around to channel 1
    EXPECT_EQ(in.channels.active, 1);

    Interaction grey = make();
    for (char k : {'1', 'c', 'v', 'b'}) EXPECT_FALSE(grey.apply(key(k), 0, 1, 0).key);
    EXPECT_EQ(grey.channels, node::ChannelView{});
    EXPECT_FALSE(grey.keyState('1').contains("channels"));
}
