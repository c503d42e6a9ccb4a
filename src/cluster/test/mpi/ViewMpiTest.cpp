// ViewMpiTest.cpp — `voxwall view` under `mpirun -np 3` on its own Xvfb: a window per tile on the
// render nodes (--windowed), the control window on rank 0. Scripted drag, release, wait: the
// fallback while dragging, the levels refining after the release in order and together on every
// tile, the same drag again read from the nodes' caches, a screenshot of the whole wall that
// shows the volume on every tile. Label "mpi".
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "MpiTestUtil.h"
#include "voxwall/render/Image.h"
#include "voxwall/test/TestWalls.h"
#include "voxwall/test/ViewLog.h"
#include "voxwall/test/XvfbServer.h"

namespace {

namespace fs = std::filesystem;
using namespace voxwall::test;

class ViewMpi : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_FALSE(mX.display().empty()) << "Xvfb did not start (is it installed?)";
        mDir = fs::temp_directory_path() / ("voxwall-view-mpi-" + std::to_string(::getpid()));
        fs::remove_all(mDir);
        fs::create_directories(mDir);
        const auto nii = (mDir / "p.nii").string();
        ASSERT_EQ(
            shell(kExe + " synth " + nii + " --dims 64,64,64 --kind shepp-logan --no-progress")
                .exitCode,
            0);
        ASSERT_EQ(
            shell(kExe + " convert " + nii + " " + store() + " --depth 3 --levels 3 --no-progress")
                .exitCode,
            0);
        // 2x2 tiles on two nodes (both this machine: rank order decides).
        std::ofstream(mDir / "wall.json")
            << testWallJson("test-2x2", 2, 2, 320, 200,
                            {{"nodeA", {{0, 0, 0}, {1, 0, 1}}}, {"nodeB", {{0, 1, 0}, {1, 1, 1}}}});
        std::ofstream(mDir / "script.json") << viewSessionScript();
    }
    void TearDown() override { fs::remove_all(mDir); }

    std::string store() const { return (mDir / "p.store").string(); }

    /// `view` on 3 ranks in windows, playing mDir/`script`, writing its log and screenshot there.
    ShellResult windowed(const std::string& extra, const std::string& script,
                         const std::string& log, const std::string& shot) {
        return view(3, "--windowed " + extra + " --script " + (mDir / script).string() + " --log " +
                           log + " --screenshot " + shot);
    }
    ShellResult view(int np, const std::string& extra) {
        return shell(mpirun(np, "-x DISPLAY=" + mX.display()) + kExe + " view " + store() +
                     " --wall " + (mDir / "wall.json").string() +
                     " --window-width 400 --zoom 2.5 --fallback-budget 512 --refine-ms 40"
                     " --cache-mb 64 --frames 3000 " +
                     extra);
    }

    XvfbServer mX;
    fs::path mDir;
};

TEST_F(ViewMpi, WindowPerTileFallbackWhileDraggingLevelsInOrderAndTheCacheWorks) {
    const auto log = (mDir / "log.jsonl").string(), shot = (mDir / "wall.png").string();
    const ShellResult r = windowed("--no-prefetch", "script.json", log, shot);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto events = readLog(log);
    ASSERT_FALSE(events.empty());
    const auto start = ofType(events, "start");
    ASSERT_EQ(start.size(), 1u);
    EXPECT_EQ(start[0]["ranks"], 3);
    EXPECT_EQ(start[0]["assignment"]["ranks"].size(), 2u);
    const int fallback = ofType(events, "fallback").at(0)["level"];
    EXPECT_EQ(fallback, 3);

    // Every frame drawn while dragging is the fallback.
    int dragFrames = 0;
    for (const auto& f : ofType(events, "frame"))
        if (f["dragging"].get<bool>()) {
            ++dragFrames;
            EXPECT_EQ(f["shown"], "fallback") << f.dump();
            EXPECT_EQ(f["level"], fallback);
        }
    EXPECT_GE(dragFrames, 10);  // two drags of 6 moves

    // Four refinements (start-up, drag, reset, the same drag), each 2 -> 1 -> 0, every tile of
    // both nodes at the step's level in the frame that shows it.
    const auto starts = ofType(events, "refine-start");
    ASSERT_EQ(starts.size(), 4u);
    for (int n = 1; n <= 4; ++n) {
        std::vector<int> levels;
        for (const auto& e : ofType(events, "refine"))
            if (e["refinement"] == n) {
                levels.push_back(e["level"]);
                ASSERT_EQ(e["tileLevels"].size(), 4u);
                for (const auto& tl : e["tileLevels"]) EXPECT_EQ(tl, e["level"]) << e.dump();
            }
        EXPECT_EQ(levels, (std::vector<int>{2, 1, 0})) << "refinement " << n;
    }
    EXPECT_EQ(ofType(events, "refined").size(), 4u);

    // The caches: the reset view and the same drag again read fewer bytes.
    expectTheCacheServesTheReturn(events);

    // The control window's wall: the volume on all four tiles.
    const auto img = voxwall::render::readPng(shot);
    EXPECT_EQ(img.width, 400);
    EXPECT_GT(contentFraction(img), 0.3);
    for (int ty = 0; ty < 2; ++ty)
        for (int tx = 0; tx < 2; ++tx) {
            int lit = 0;
            for (int y = ty * img.height / 2; y < (ty + 1) * img.height / 2; ++y)
                for (int x = tx * img.width / 2; x < (tx + 1) * img.width / 2; ++x)
                    lit += img.at(x, y)[0] > 40;
            EXPECT_GT(lit, img.width * img.height / 40) << "tile " << tx << "," << ty;
        }
    EXPECT_NE(r.out.find("refined in"), std::string::npos) << r.out;
}

TEST_F(ViewMpi, FullscreenTileWindowsOnTheConfiguredMonitor) {
    // Two nodes, one tile each on display 0: each node's window covers Xvfb's one monitor.
    std::ofstream(mDir / "wall-2x1.json") << testWallJson(
        "test-2x1", 2, 1, 320, 200, {{"nodeA", {{0, 0, 0}}}, {"nodeB", {{1, 0, 0}}}},
        /*bezels=*/false);
    std::ofstream(mDir / "quick.json") << R"({"events": [
  {"type": "wait", "until": "refined", "timeout": 60}, {"type": "quit"}]})";
    const auto log = (mDir / "full.jsonl").string(), shot = (mDir / "full.png").string();
    const ShellResult r =
        shell(mpirun(3, "-x DISPLAY=" + mX.display()) + kExe + " view " + store() + " --wall " +
              (mDir / "wall-2x1.json").string() +
              " --window-width 320 --zoom 2.5 --fallback-budget 512 --refine-ms 40 --script " +
              (mDir / "quick.json").string() + " --log " + log + " --screenshot " + shot);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto events = readLog(log);
    ASSERT_EQ(ofType(events, "refined").size(), 1u);
    // Fullscreen tiles render at the wall file's tile resolution (scale 1), fill the monitor,
    // and come back downscaled to the control window's mosaic: 320 px wide.
    const auto img = voxwall::render::readPng(shot);
    EXPECT_EQ(img.width, 320);
    EXPECT_GT(contentFraction(img), 0.2);
}

// --renderer gl: each node's GL context is a hidden window that shares its objects with the
// node's tile windows (the pictures go into them in-GPU; only the mosaic's downscaled tiles are
// read back), and the wall refines as with the CPU.
TEST_F(ViewMpi, GlNodesDrawIntoTheWindowsThatShareTheirContext) {
    std::ofstream(mDir / "quick.json") << R"({"events": [
  {"type": "wait", "until": "refined", "timeout": 60}, {"type": "quit"}]})";
    const auto log = (mDir / "gl.jsonl").string(), shot = (mDir / "gl.png").string();
    const ShellResult r = windowed("--renderer gl", "quick.json", log, shot);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto events = readLog(log);
    const auto start = ofType(events, "start");
    ASSERT_EQ(start.size(), 1u);
    EXPECT_EQ(start[0]["renderer"], "gl");
    EXPECT_NE(start[0]["gl"].get<std::string>().find("GLFW window"), std::string::npos)
        << start[0].dump();
    ASSERT_EQ(ofType(events, "refined").size(), 1u);
    const auto img = voxwall::render::readPng(shot);
    EXPECT_EQ(img.width, 400);
    EXPECT_GT(contentFraction(img), 0.3);
}

TEST_F(ViewMpi, FullscreenOnAMissingMonitorEndsTheJobWithOneLine) {
    // The wall file puts the second tile of each node on display 1; Xvfb has one monitor.
    const ShellResult r = view(3, "");
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_NE(r.out.find("monitor 1"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--windowed"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("rank"), std::string::npos) << r.out;
}

}  // namespace

namespace {

TEST(ViewMpiUsage, AUsageErrorIsPrintedOnceNotOncePerRank) {
    const ShellResult r = shell(mpirun(3) + kExe + " view /nonexistent --frames x");
    EXPECT_EQ(r.exitCode, 2) << r.out;
    const std::string line = "voxwall: Could not convert: --frames = x";
    const size_t first = r.out.find(line);
    ASSERT_NE(first, std::string::npos) << r.out;
    EXPECT_EQ(r.out.find(line, first + 1), std::string::npos) << r.out;
}

// A start-up error (a wall that is no preset and no file, before the store is opened): one line
// from rank 0, every rank exits with its code (2: the --wall value), none before the line is out.
TEST(ViewMpiUsage, AStartUpErrorIsPrintedOnceWithItsCode) {
    const ShellResult r =
        shell(mpirun(3) + kExe + " view /nonexistent --wall /nonexistent-wall-file.json");
    EXPECT_EQ(r.exitCode, 2) << r.out;
    const std::string line = "voxwall: error: rank 0 (host ";
    const size_t first = r.out.find(line);
    ASSERT_NE(first, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("nonexistent-wall-file.json", first), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("voxwall: error:", first + 1), std::string::npos) << r.out;
}

}  // namespace
