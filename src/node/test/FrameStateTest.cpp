// FrameStateTest.cpp — frame states survive the wire exactly, transfer function included.
#include "voxwall/node/FrameState.h"

#include <gtest/gtest.h>

#include <functional>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::node;

TEST(FrameState, RoundTripsWithTheTransferFunctionTable) {
    FrameState s;
    s.frame = 42;
    s.view.rotateDeg = {12.5, -30.25, 1.0 / 3.0};
    s.view.zoom = 1.7;
    s.view.pan = {0.1, -0.2, 0};
    s.view.projection = view::Projection::Perspective;
    s.interacting = true;
    s.targetLevel = 3;
    auto tf = render::TransferFunction::preset("ct-bone");
    tf.setWindow(10, 200);
    tf.scaleOpacity(0.5);
    s.tf = tf;
    const FrameState r = FrameState::parse(s.serialize());
    EXPECT_EQ(r.frame, 42);
    EXPECT_EQ(r.view.toJson(), s.view.toJson());
    EXPECT_TRUE(r.interacting);
    EXPECT_EQ(r.targetLevel, 3);
    EXPECT_FALSE(r.waitForLoads);
    EXPECT_FALSE(r.quit);
    ASSERT_TRUE(r.tf);
    EXPECT_EQ(r.tf->name(), "ct-bone");
    EXPECT_EQ(r.tf->lut(), tf.lut());  // bit for bit: every node draws with the same table
    EXPECT_EQ(r.tf->window(), tf.window());
}

TEST(FrameState, WithoutTransferFunctionStaysSmall) {
    FrameState s;
    EXPECT_LT(s.serialize().size(), 400u);
    EXPECT_FALSE(FrameState::parse(s.serialize()).tf);
}

TEST(FrameState, MalformedIsAFormatError) {
    EXPECT_THROW(FrameState::parse("{"), FormatError);
    EXPECT_THROW(FrameState::parse(R"({"frame": 1})"), FormatError);
}

TEST(FrameState, MethodAndModeTravelOnlyWhenSet) {
    FrameState s;
    s.method = render::Method::Slice;
    s.mode = render::Mode::Iso;
    const FrameState r = FrameState::parse(s.serialize());
    EXPECT_EQ(r.method, render::Method::Slice);
    EXPECT_EQ(r.mode, render::Mode::Iso);
    const FrameState none = FrameState::parse(FrameState{}.serialize());
    EXPECT_FALSE(none.method);
    EXPECT_FALSE(none.mode);
    auto j = s.toJson();
    j["mode"] = "volume";
    EXPECT_THROW(FrameState::fromJson(j), FormatError);
}

TEST(FrameState, ChannelSettingsTravelWhenSetAndAreBounded) {
    FrameState s;
    s.channels = ChannelView{0b101, 2, render::ChannelBlend::Max};
    const FrameState r = FrameState::parse(s.serialize());
    ASSERT_TRUE(r.channels);
    EXPECT_EQ(*r.channels, *s.channels);
    EXPECT_TRUE(r.channels->shown(0));
    EXPECT_FALSE(r.channels->shown(1));
    EXPECT_TRUE(r.channels->shown(2));
    EXPECT_FALSE(r.channels->shown(16));
    EXPECT_FALSE(FrameState::parse(FrameState{}.serialize()).channels);
    for (auto edit : std::vector<std::function<void(nlohmann::json&)>>{
             [](nlohmann::json& j) { j["channels"]["visible"] = 1 << 16; },
             [](nlohmann::json& j) { j["channels"]["visible"] = -1; },
             [](nlohmann::json& j) { j["channels"]["active"] = 16; },
             [](nlohmann::json& j) { j["channels"]["active"] = -1; },
             [](nlohmann::json& j) { j["channels"]["blend"] = "over"; },
             [](nlohmann::json& j) { j["channels"].erase("blend"); },
             [](nlohmann::json& j) { j["channels"] = "all"; }}) {
        auto j = s.toJson();
        edit(j);
        EXPECT_THROW(FrameState::fromJson(j), FormatError) << j.dump();
    }
}
