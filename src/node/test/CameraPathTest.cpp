// CameraPathTest.cpp — camera path files: segments, overrides, interpolation, errors.
#include "voxwall/node/CameraPath.h"

#include <gtest/gtest.h>

#include <fstream>

#include "voxwall/core/Error.h"
#include "voxwall/test/TempDir.h"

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
    EXPECT_NE(
        err(R"([{"frames": 0}])").find("'frames' is 0, not a whole number of frames in 1..100000"),
        std::string::npos);
    EXPECT_NE(err(R"([{"interacting": true, "until": "refined"}])").find("still"),
              std::string::npos);
    EXPECT_NE(err(R"([{"view": {"zoom": -1}}])").find("segment 0"), std::string::npos);
    EXPECT_NE(err(R"([{"frames": "x"}])").find("segment 0"), std::string::npos);
}

TEST(CameraPath, MissingFileIsAnIoError) {
    EXPECT_THROW(CameraPath::load("/nonexistent/path.json", {}), IoError);
}

TEST(CameraPath, FrameCountsAreWholeNumbersUpToTheBound) {
    auto err = [](const std::string& text) {
        try {
            CameraPath::fromJson(json::parse(text), {}, "path.json");
        } catch (const FormatError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    // 1e20 was converted to an int first and reported as "at least 1"; 1e9 was accepted.
    EXPECT_EQ(err(R"([{"frames": 1e20}])"),
              "path.json: segment 0: 'frames' is 1e+20, not a whole number of frames in 1..100000");
    EXPECT_EQ(err(R"([{"frames": 1000000000}])"),
              "path.json: segment 0: 'frames' is 1000000000, not a whole number of frames in "
              "1..100000");
    EXPECT_NE(err(R"([{"frames": 2.5}])").find("'frames' is 2.5"), std::string::npos);
    EXPECT_NE(err(R"([{"frames": -1}])").find("'frames' is -1"), std::string::npos);
    EXPECT_NE(err(R"([{"frames": true}])").find("'frames' is true"), std::string::npos);
    EXPECT_NE(
        err(R"([{"until": "refined", "max_frames": 1e9}])").find("'max_frames' is 1000000000.0"),
        std::string::npos);
    // The bound is on the whole path: 100000 frames in one segment or over several.
    EXPECT_EQ(err(R"([{"frames": 100000}])"), "no error");
    EXPECT_EQ(err(R"([{"frames": 60000}, {"frames": 40000}])"), "no error");
    EXPECT_EQ(err(R"([{"frames": 60000}, {"frames": 40001}])"),
              "path.json: segments 0..1 ask for 100001 frames, more than the 100000 a camera "
              "path may have (each frame writes two PNG files)");
    EXPECT_EQ(
        CameraPath::fromJson(json::parse(R"([{"frames": 7.0}])"), {}, "p").segments()[0].frames, 7);
}

TEST(CameraPath, AFileNestedTooDeepIsOneErrorNamingIt) {
    voxwall::test::TempDir t;
    {
        std::ofstream f(t / "deep.json");
        f << std::string(1000000, '[');
    }
    try {
        CameraPath::load(t / "deep.json", {});
        FAIL() << "accepted";
    } catch (const FormatError& e) {
        EXPECT_EQ(std::string(e.what()), (t / "deep.json") + ": JSON nested deeper than 64 levels");
    }
}
