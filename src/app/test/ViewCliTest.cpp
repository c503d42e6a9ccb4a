// CLI tests of `voxwall view` under Xvfb: scripted drags, the fallback while dragging, levels
// refining in order after the release, the cache (the same drag again reads fewer bytes) and the
// hull prefetch, asserted on the viewer's JSON event log and its screenshot.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/render/Image.h"
#include "voxwall/test/TestWalls.h"
#include "voxwall/test/ViewLog.h"
#include "voxwall/test/XvfbServer.h"

using namespace voxwall::test;
using nlohmann::json;

namespace {

class ViewCli : public ::testing::Test {
  protected:
    void SetUp() override {
        if (!mX.display().empty()) {
            ::setenv("DISPLAY", mX.display().c_str(), 1);
            ::setenv("LP_NUM_THREADS", "1", 1);  // several llvmpipe users share two cores
        }
        ASSERT_FALSE(mX.display().empty()) << "Xvfb did not start (is it installed?)";
        // 64^3 phantom in 8^3 bricks: enough bricks for views to differ in what they read.
        const auto synth = runVoxwall("synth " + mDir / "p.nii" +
                                      " --dims 64,64,64 --kind shepp-logan --no-progress");
        ASSERT_EQ(synth.exitCode, 0) << synth.out;
        const auto conv = runVoxwall("convert " + mDir / "p.nii" + " " + mDir / "p.store" +
                                     " --depth 3 --levels 3 --no-progress");
        ASSERT_EQ(conv.exitCode, 0) << conv.out;
        std::ofstream(mDir / "wall.json")
            << testWallJson("test-2x1", 2, 1, 320, 200, {{"localhost", {{0, 0, 0}, {1, 0, 1}}}});
        // Drag, release, wait; reset; the same drag again; the level overlay's screenshot.
        std::ofstream(mDir / "script.json") << viewSessionScript(
            R"({"type": "key", "key": "l"}, {"type": "screenshot", "file": ")" +
            mDir / "levels.png" + R"("},)");
    }

    CliResult view(const std::string& extra, const std::string& logName) {
        return runVoxwall(
            "view " + mDir / "p.store" + " --wall " + mDir / "wall.json" +
            " --windowed --window-width 400 --zoom 2.5 --fallback-budget 512 --refine-ms 40"
            " --cache-mb 64 --frames 3000 --script " +
            mDir / "script.json" + " --log " + mDir / logName + " --screenshot " +
            mDir / (logName + ".png") + " " + extra);
    }

    XvfbServer mX;
    CliTempDir mDir;
};

}  // namespace

TEST_F(ViewCli, FallbackWhileDraggingThenLevelsInOrderAndTheCacheWorks) {
    // Without the hull prefetch, so that what the second drag saves is the cache's doing alone.
    const auto r = view("--no-prefetch", "log.jsonl");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto log = readLog(mDir / "log.jsonl");
    ASSERT_FALSE(log.empty());

    // The fallback is level 3 (8^3 voxels within 512).
    const auto fallback = ofType(log, "fallback");
    ASSERT_FALSE(fallback.empty());
    EXPECT_EQ(fallback.back()["level"], 3);

    // Every frame drawn while the mouse was down shows the fallback; there are such frames.
    int dragFrames = 0;
    for (const auto& f : ofType(log, "frame"))
        if (f["dragging"].get<bool>()) {
            ++dragFrames;
            EXPECT_EQ(f["shown"], "fallback") << f.dump();
            EXPECT_EQ(f["level"], 3);
        }
    EXPECT_GE(dragFrames, 10);  // two drags of 6 moves

    // Four refinements (start-up, drag, reset, the same drag), each stepping 2, 1, 0 in order,
    // each step after its release, tiles never finer than the target.
    const auto starts = ofType(log, "refine-start");
    ASSERT_EQ(starts.size(), 4u);
    for (const auto& s : starts) {
        const int n = s["refinement"];
        EXPECT_EQ(s["startLevel"], 2);
        std::vector<int> levels;
        for (const auto& e : ofType(log, "refine"))
            if (e["refinement"] == n) {
                levels.push_back(e["level"]);
                EXPECT_GE(e["frame"].get<int>(), s["frame"].get<int>());
                for (const auto& tl : e["tileLevels"])
                    EXPECT_GE(tl.get<int>(), e["level"].get<int>());
            }
        const int finest = s["finest"];
        std::vector<int> expected;
        for (int k = 2; k >= finest; --k) expected.push_back(k);
        EXPECT_EQ(levels, expected) << "refinement " << n;
    }
    EXPECT_EQ(ofType(log, "refined").size(), 4u);

    // Between a release and its first step the wall shows the fallback, then tiles.
    const auto frames = ofType(log, "frame");
    EXPECT_EQ(frames.back()["shown"], "tiles");
    EXPECT_EQ(frames.back()["level"], starts.back()["finest"]);

    // The cache: the reset view and the same drag again read fewer bytes.
    expectTheCacheServesTheReturn(log);

    // The whole-wall screenshot shows the volume, not just background and bezels.
    const auto shot = voxwall::render::readPng(mDir / "log.jsonl.png");
    EXPECT_EQ(shot.width, 400);
    EXPECT_GT(contentFraction(shot), 0.05);
    // The level overlay screenshot tints finest-level tiles red (level 0).
    const auto levels = voxwall::render::readPng(mDir / "levels.png");
    int64_t red = 0;
    for (int y = 0; y < levels.height; ++y)
        for (int x = 0; x < levels.width; ++x) {
            const uint8_t* p = levels.at(x, y);
            if (p[0] > 70 && p[0] > 2.5 * p[1] && p[0] > 2.5 * p[2]) ++red;
        }
    EXPECT_GT(double(red) / (double(levels.width) * levels.height), 0.2);
    // The human log has a line per refinement step with the cache numbers.
    EXPECT_NE(r.out.find("refine: level 0"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("cache hits"), std::string::npos);
}

TEST_F(ViewCli, HullPrefetchMakesTheDragCheaper) {
    const auto plain = view("--no-prefetch", "plain.jsonl");
    ASSERT_EQ(plain.exitCode, 0) << plain.out;
    const auto r = view("", "prefetch.jsonl");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto log = readLog(mDir / "prefetch.jsonl");
    const auto prefetch = ofType(log, "prefetch");
    ASSERT_FALSE(prefetch.empty());
    uint64_t prefetched = 0;
    for (const auto& p : prefetch) {
        prefetched += p["stats"]["bytesRead"].get<uint64_t>();
        EXPECT_EQ(p["evictions"], 0);
        EXPECT_FALSE(p["cacheFull"].get<bool>());
    }
    EXPECT_GT(prefetched, 0u);
    // After the start-up view's hull was prefetched, the drag reads less than without it.
    const auto withHull = bytesPerRefinement(log),
               without = bytesPerRefinement(readLog(mDir / "plain.jsonl"));
    EXPECT_LT(withHull.at(2), without.at(2));
    EXPECT_EQ(withHull.at(1), without.at(1));
}

TEST_F(ViewCli, ErrorsAreOneLine) {
    const auto badScript = mDir / "bad.json";
    std::ofstream(badScript) << R"({"events": [{"type": "jump"}]})";
    auto r = runVoxwall("view " + mDir / "p.store" + " --wall " + mDir / "wall.json" +
                        " --script " + badScript);
    EXPECT_EQ(r.exitCode, 4) << r.out;
    EXPECT_NE(r.out.find("unknown type 'jump'"), std::string::npos) << r.out;
    r = runVoxwall("view " + mDir / "missing.store");
    EXPECT_EQ(r.exitCode, 3) << r.out;
    r = runVoxwall("view " + mDir / "p.store" + " --refine-ms -1");
    EXPECT_EQ(r.exitCode, 2) << r.out;
    ::setenv("DISPLAY", ":9999", 1);
    r = runVoxwall("view " + mDir / "p.store" + " --frames 1");
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_NE(r.out.find("DISPLAY=:9999"), std::string::npos) << r.out;
}
