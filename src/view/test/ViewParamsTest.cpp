// ViewParams: the view file and its validation.
#include "voxwall/view/ViewParams.h"

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::view;
using nlohmann::json;

TEST(ViewParams, JsonRoundTrip) {
    ViewParams p;
    p.rotateDeg = {10, 20, 30};
    p.zoom = 2.5;
    p.scale = {1, 2, 0.5};
    p.pan = {0.1, -0.2, 0.3};
    p.projection = Projection::Perspective;
    p.eye = glm::dvec3(0.5, 0.2, 3);
    const ViewParams q = ViewParams::fromJson(p.toJson(), "v.json");
    EXPECT_EQ(q.toJson(), p.toJson());
}

TEST(ViewParams, DefaultsAndShortPan) {
    const ViewParams p =
        ViewParams::fromJson(json::parse(R"({"pan": [0.5, 0.25], "projection": "ortho"})"), "v");
    EXPECT_EQ(p.pan, glm::dvec3(0.5, 0.25, 0));
    EXPECT_EQ(p.zoom, 1);
    EXPECT_EQ(p.projection, Projection::Orthographic);
}

TEST(ViewParams, BadFilesFailClearly) {
    auto err = [](const char* text) {
        try {
            ViewParams::fromJson(json::parse(text), "v.json");
        } catch (const FormatError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(err(R"({"zoom": 0})").find("v.json: zoom must be a positive number"),
              std::string::npos);
    EXPECT_NE(err(R"({"rotate": [1, 2]})").find("'rotate' must be an array of 3 numbers"),
              std::string::npos);
    EXPECT_NE(err(R"({"projection": "fisheye"})").find("'projection'"), std::string::npos);
    EXPECT_NE(err(R"({"eye": [0, 0, -1]})").find("in front of the wall"), std::string::npos);
    EXPECT_NE(err(R"({"zoon": 2})").find("unknown key 'zoon'"), std::string::npos);
}

TEST(ViewParams, ChannelsAndBlendRoundTripAndAreChecked) {
    const ViewParams p =
        ViewParams::fromJson(json::parse(R"({"channels": [0, 2], "blend": "max"})"), "v.json");
    EXPECT_EQ(p.channels, (std::vector<int>{0, 2}));
    EXPECT_EQ(p.blend, "max");
    EXPECT_EQ(ViewParams::fromJson(p.toJson(), "v.json"), p);
    EXPECT_FALSE(ViewParams{}.toJson().contains("channels"));  // only when set
    for (const char* bad :
         {R"({"channels": [2, 1]})", R"({"channels": [1, 1]})", R"({"channels": [16]})",
          R"({"channels": [-1]})", R"({"channels": []})", R"({"channels": "0,1"})",
          R"({"channels": [0.5]})", R"({"blend": "over"})", R"({"blend": 1})"})
        EXPECT_THROW(ViewParams::fromJson(json::parse(bad), "v.json"), FormatError) << bad;
}
