// `voxwall render` of colour and multichannel stores, stores made at test time by
// `voxwall convert` of TIFFs that /usr/bin/python3's tifffile writes: an RGB stack with a red
// cube renders red (G = B = 0 within 2/255; CPU ray caster and GL slicer); a two-channel ImageJ
// hyperstack (green and magenta by default) renders each channel alone with only its colour, and
// both together as their sum (additive) or per-component maximum (max); stats.json and the summary
// name what is shown;
// --channels / --blend / --channel-window errors are one line.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/render/Image.h"

using namespace voxwall;
using namespace voxwall::test;

namespace {

// 24^3 volumes: an RGB stack whose cube [8, 16)^3 is pure red (the rest 0), and a ZCYX hyperstack
// whose channel 0 is 200 in x in [4, 14), channel 1 200 in x in [10, 20) (y, z in [6, 18)).
void writeTiffs(const CliTempDir& t) {
    std::ofstream(t / "make.py") << R"(
import sys
import numpy as np
import tifffile
D = sys.argv[1]
rgb = np.zeros((24, 24, 24, 3), np.uint8)
rgb[8:16, 8:16, 8:16, 0] = 255
tifffile.imwrite(D + '/rgb.tif', rgb, photometric='rgb')
hs = np.zeros((24, 2, 24, 24), np.uint8)
hs[6:18, 0, 6:18, 4:14] = 200
hs[6:18, 1, 6:18, 10:20] = 200
tifffile.imwrite(D + '/hs.tif', hs, imagej=True, metadata={'axes': 'ZCYX'})
)";
    ASSERT_EQ(std::system(("/usr/bin/python3 " + (t / "make.py") + " " + t.path.string()).c_str()),
              0);
}

std::string convert(const CliTempDir& t, const std::string& tif, const std::string& store) {
    const auto r = runVoxwall("-q convert " + (t / tif) + " " + (t / store) +
                              " --levels 2 --depth 1 --no-progress");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return t / store;
}

// The renders: the whole desktop wall, small; by default the CPU ray caster (what auto picks on
// llvmpipe).
CliResult renderStore(const std::string& store, const std::string& out, const std::string& extra,
                      const std::string& how = "--renderer cpu") {
    return runVoxwall("render " + store + " --wall desktop --scale 0.08 --rotate 20,30,0 " + how +
                      " --no-tile-images --out " + out + " " + extra);
}

render::Image wallOf(const std::string& out) {
    return render::readPng(std::filesystem::path(out) / "wall.png");
}

nlohmann::json statsOf(const std::string& out) {
    return nlohmann::json::parse(std::ifstream(std::filesystem::path(out) / "stats.json"));
}

class ChannelsRenderCli : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        sDir = new CliTempDir;
        writeTiffs(*sDir);
        sRgb = convert(*sDir, "rgb.tif", "rgb.store");
        sTwo = convert(*sDir, "hs.tif", "two.store");
    }
    static void TearDownTestSuite() { delete sDir; }
    static CliTempDir* sDir;
    static std::string sRgb, sTwo;
};
CliTempDir* ChannelsRenderCli::sDir = nullptr;
std::string ChannelsRenderCli::sRgb, ChannelsRenderCli::sTwo;

}  // namespace

// The CPU ray caster and the GL slicer alike.
TEST_F(ChannelsRenderCli, RedCubeRendersRed) {
    for (const std::string how : {"--renderer cpu", "--renderer gl --method slice"}) {
        SCOPED_TRACE(how);
        const auto out = *sDir / "rgb-out";
        const auto r = renderStore(sRgb, out, "", how);
        ASSERT_EQ(r.exitCode, 0) << r.out;
        EXPECT_NE(r.out.find("channels: rgb"), std::string::npos) << r.out;
        const auto img = wallOf(out);
        // The cube fills the centre: opaque red there (its luminance through the gray TF over
        // eight voxels is all but opaque); G and B are 0 everywhere.
        const uint8_t* c = img.at(img.width / 2, img.height / 2);
        EXPECT_GE(c[0], 200);
        int red = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const uint8_t* p = img.at(x, y);
                ASSERT_LE(p[1], 2) << x << "," << y;
                ASSERT_LE(p[2], 2) << x << "," << y;
                red += p[0] > 100;
            }
        EXPECT_GT(red, img.width * img.height / 50);
        const auto s = statsOf(out);
        EXPECT_EQ(s["interpretation"], "rgb");
        ASSERT_EQ(s["channels"].size(), 3u);
        EXPECT_EQ(s["channels"][0]["name"], "R");
        EXPECT_EQ(s["channels"][0]["colour"], "#ff0000");
        EXPECT_EQ(s["channels"][2]["shown"], true);
    }
}

TEST_F(ChannelsRenderCli, TextureBytesCountEveryChannel) {
    // 0.02 MiB = 20971 bytes: 6990 RGB voxels (3 bytes each), so the 24^3 = 13824 voxels of
    // level 0 do not fit (they would as one 8-bit channel) and level 1 is drawn.
    const auto out = *sDir / "texmb";
    ASSERT_EQ(renderStore(sRgb, out, "--texture-mb 0.02").exitCode, 0);
    const auto s = statsOf(out);
    EXPECT_EQ(s["budget"], 20971 / 3);
    EXPECT_EQ(s["tiles"][0]["level"], 1);
    EXPECT_EQ(s["fallback_level"], 1);
}

TEST_F(ChannelsRenderCli, EachChannelAloneShowsOnlyItsColourAndBothAreTheSumOrTheMax) {
    const auto run = [&](const std::string& name, const std::string& extra) {
        const auto out = *sDir / name;
        const auto r = renderStore(sTwo, out, extra);
        EXPECT_EQ(r.exitCode, 0) << r.out;
        return std::make_pair(wallOf(out), r.out);
    };
    const auto [g, gOut] = run("ch0", "--channels 0");
    const auto [m, mOut] = run("ch1", "--channels 1");
    const auto [both, bothOut] = run("ch01", "--channels 0,1");
    const auto [mx, mxOut] = run("max", "--channels 0,1 --blend max");
    EXPECT_NE(gOut.find("channels: multichannel: 0 ch0 (additive)"), std::string::npos) << gOut;
    EXPECT_NE(mxOut.find("channels: multichannel: 0 ch0, 1 ch1 (max)"), std::string::npos) << mxOut;
    ASSERT_EQ(g.width, both.width);
    int green = 0, magenta = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const uint8_t *pg = g.at(x, y), *pm = m.at(x, y), *pb = both.at(x, y),
                          *px = mx.at(x, y);
            // Channel 0 is green: no red, no blue; channel 1 magenta: no green.
            ASSERT_LE(pg[0], 2);
            ASSERT_LE(pg[2], 2);
            ASSERT_LE(pm[1], 2);
            green += pg[1] > 60;
            magenta += pm[0] > 60 && pm[2] > 60;
            for (int k = 0; k < 3; ++k) {
                ASSERT_NEAR(pb[k], std::min(255, pg[k] + pm[k]), 2) << x << "," << y << " " << k;
                ASSERT_NEAR(px[k], std::max(pg[k], pm[k]), 2) << x << "," << y << " " << k;
            }
        }
    const int64_t pixels = int64_t(g.width) * g.height;
    EXPECT_GT(green, pixels / 50);
    EXPECT_GT(magenta, pixels / 50);
    const auto s = statsOf(*sDir / "ch1");
    EXPECT_EQ(s["interpretation"], "multichannel");
    EXPECT_EQ(s["blend"], "additive");
    EXPECT_EQ(s["channels"][0]["shown"], false);
    EXPECT_EQ(s["channels"][1]["shown"], true);
    EXPECT_EQ(s["channels"][1]["colour"], "#ff00ff");
}

TEST_F(ChannelsRenderCli, AViewFileChoosesTheChannelsAndTheFlagsOverrideIt) {
    std::ofstream(*sDir / "v.json")
        << R"({"rotate": [20, 30, 0], "channels": [1], "blend": "max"})";
    const auto out = *sDir / "viewfile";
    ASSERT_EQ(renderStore(sTwo, out, "--view " + (*sDir / "v.json")).exitCode, 0);
    auto s = statsOf(out);
    EXPECT_EQ(s["channels"][0]["shown"], false);
    EXPECT_EQ(s["blend"], "max");
    ASSERT_EQ(
        renderStore(sTwo, out, "--view " + (*sDir / "v.json") + " --channels 0 --blend additive")
            .exitCode,
        0);
    s = statsOf(out);
    EXPECT_EQ(s["channels"][0]["shown"], true);
    EXPECT_EQ(s["channels"][1]["shown"], false);
    EXPECT_EQ(s["blend"], "additive");
}

TEST_F(ChannelsRenderCli, ChannelWindowOverridesTheDefault) {
    // Channel 1's window [0, 2000]: its 200 is a tenth of the ramp, so magenta dims. (Each test
    // runs in its own process under ctest: this one renders its own reference.)
    const auto dim = *sDir / "dim", ref = *sDir / "ch1-ref";
    ASSERT_EQ(renderStore(sTwo, ref, "--channels 1").exitCode, 0);
    ASSERT_EQ(renderStore(sTwo, dim, "--channels 1 --channel-window 1:0,2000").exitCode, 0);
    const auto full = wallOf(ref), faint = wallOf(dim);
    const uint8_t *a = full.at(full.width / 2, full.height / 2),
                  *b = faint.at(faint.width / 2, faint.height / 2);
    EXPECT_GT(a[0], 60);
    EXPECT_LT(b[0], a[0] / 2);
}

TEST_F(ChannelsRenderCli, ChannelErrorsAreOneLine) {
    const auto out = *sDir / "err";
    expectOneLineError(renderStore(sTwo, out, "--channels 2"), 2, "channel 2 is not in the store");
    expectOneLineError(renderStore(sTwo, out, "--channels 16"), 2, "--channels");
    expectOneLineError(renderStore(sTwo, out, "--channels x"), 2, "--channels");
    expectOneLineError(renderStore(sTwo, out, "--blend over"), 2, "--blend");
    expectOneLineError(renderStore(sTwo, out, "--channel-window 0:5"), 2, "--channel-window");
    expectOneLineError(renderStore(sTwo, out, "--channel-window 0:9,3"), 2, "--channel-window");
    expectOneLineError(renderStore(sTwo, out, "--channel-window 3:0,9"), 2, "channel 3");
    expectOneLineError(renderStore(sRgb, out, "--channels 0"), 2, "multichannel store");
}

TEST_F(ChannelsRenderCli, GreyStoreIsAsBefore) {
    const auto store = phantomStore(*sDir);
    const auto out = *sDir / "grey";
    const auto r = renderStore(store, out, "");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(r.out.find("channels:"), std::string::npos) << r.out;
    const auto s = statsOf(out);
    EXPECT_EQ(s["interpretation"], "grey");
    EXPECT_FALSE(s.contains("channels"));
    expectOneLineError(renderStore(store, out, "--channels 0"), 2, "multichannel store");
}

// `voxwall synth --kind histology`: a deterministic RGBA NRRD that converts to an rgba store and
// slices as stained tissue (pink stroma: R above G and B at the centre); raw output is refused.
TEST_F(ChannelsRenderCli, SynthHistologyIsAnRgbaVolume) {
    const std::string a = *sDir / "h.nrrd", b = *sDir / "h2.nrrd";
    for (const auto& f : {a, b})
        ASSERT_EQ(
            runVoxwall("synth " + f + " --kind histology --dims 40,40,32 --no-progress").exitCode,
            0);
    auto bytes = [](const std::string& f) {
        std::ifstream in(f, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    const std::string data = bytes(a);
    EXPECT_EQ(data, bytes(b));  // deterministic
    EXPECT_NE(data.find("kinds: RGBA-color"), std::string::npos);
    const auto store = convert(*sDir, "h.nrrd", "h.store");
    const auto out = *sDir / "h-out";
    const auto r = renderStore(store, out, "", "--renderer gl --method slice");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(statsOf(out)["interpretation"], "rgba");
    const auto img = wallOf(out);
    const uint8_t* c = img.at(img.width / 2, img.height / 2);
    EXPECT_GT(c[0], 60);
    EXPECT_GT(c[0], c[1]);
    EXPECT_GT(c[0], c[2]);
    expectOneLineError(runVoxwall("synth " + (*sDir / "h.raw") + " --kind histology"), 2, "NRRD");
}
