// CameraPathTest.cpp — camera path files: segments, overrides, interpolation, errors.
#include "voxwall/node/CameraPath.h"

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::node;
using nlohmann::json;

TEST(CameraPath, SegmentsStartFromThePreviousEndAndInterpolate) {
    view::ViewParams base;
    base.zoom = 0.8;
    const json j = json::parse(R"([
        {"view": {"rotate": [0, 0, 0]}, "interacting": true, "frames": 5, "to": {"rotate": [0, 40, 0]}},
        {"frames": 3},
        {"until": "refined", "max_frames": 50}
    ])");
    const auto path = CameraPath::fromJson(j, base, "path.json");
    ASSERT_EQ(path.segments().size(), 3u);
    const auto& s0 = path.segments()[0];
    EXPECT_TRUE(s0.interacting);
    EXPECT_EQ(s0.frames, 5);
    EXPECT_DOUBLE_EQ(s0.viewAt(0).rotateDeg.y, 0);
    EXPECT_DOUBLE_EQ(s0.viewAt(2).rotateDeg.y, 20);
    EXPECT_DOUBLE_EQ(s0.viewAt(4).rotateDeg.y, 40);
    EXPECT_DOUBLE_EQ(s0.viewAt(4).zoom, 0.8);  // from the command line's view
    const auto& s1 = path.segments()[1];
    EXPECT_FALSE(s1.interacting);
    EXPECT_DOUBLE_EQ(s1.viewAt(0).rotateDeg.y, 40);  // still where the move ended
    EXPECT_DOUBLE_EQ(s1.viewAt(2).rotateDeg.y, 40);
    EXPECT_TRUE(path.segments()[2].untilRefined);
    EXPECT_EQ(path.segments()[2].frames, 50);
}

TEST(CameraPath, AcceptsAnObjectWithSegments) {
    const auto path =
        CameraPath::fromJson(json::parse(R"({"segments": [{"view": {"zoom": 2}}]})"), {}, "p");
    EXPECT_DOUBLE_EQ(path.segments()[0].from.zoom, 2);
}

TEST(CameraPath, ErrorsNameTheFileAndSegment) {
    auto err = [](const char* text) {
        try {
            CameraPath::fromJson(json::parse(text), {}, "path.json");
        } catch (const FormatError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(err("[]").find("path.json"), std::string::npos);
    EXPECT_NE(err(R"([{"frame": 3}])").find("segment 0: unknown key 'frame'"), std::string::npos);
    EXPECT_NE(err(R"([{}, {"frames": 2, "to": {"zoom": 2}}])").find("segment 1"),
              std::string::npos);
    EXPECT_NE(err(R"([{"frames": 0}])").find("at least 1"), std::string::npos);
    EXPECT_NE(err(R"([{"interacting": true, "until": "refined"}])").find("still"),
              std::string::npos);
    EXPECT_NE(err(R"([{"view": {"zoom": -1}}])").find("segment 0"), std::string::npos);
    EXPECT_NE(err(R"([{"frames": "x"}])").find("segment 0"), std::string::npos);
}

TEST(CameraPath, MissingFileIsAnIoError) {
    EXPECT_THROW(CameraPath::load("/nonexistent/path.json", {}), IoError);
}
