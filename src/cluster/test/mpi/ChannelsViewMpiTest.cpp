// ChannelsViewMpiTest.cpp — `voxwall view` of a two-channel store under `mpirun -np 3` on its
// own Xvfb: the channel state goes to every node in the frame state, so a scripted
// key 2 (channel 1 off) turns magenta off on every tile of both nodes: screenshots before and
// after, the log's key line, and key B's blend. Label "mpi".
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "MpiTestUtil.h"
#include "voxwall/render/Image.h"
#include "voxwall/test/ViewLog.h"
#include "voxwall/test/XvfbServer.h"

namespace {

namespace fs = std::filesystem;
using namespace voxwall::test;
using nlohmann::json;

class ChannelsViewMpi : public TwoChannelViewTest {
  protected:
    ChannelsViewMpi() : TwoChannelViewTest("channels-mpi") {}
};

TEST_F(ChannelsViewMpi, AChannelKeyReachesEveryNode) {
    std::ofstream(dir / "script.json") << R"({"events": [
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + before +
                                              R"("},
  {"type": "key", "key": "2"},
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + after + R"("},
  {"type": "key", "key": "b"},
  {"type": "quit"}]})";
    const std::string log = (dir / "log.jsonl").string();
    const ShellResult r =
        shell(mpirun(3, "-x DISPLAY=" + x.display()) + kExe + " view " + store + " --wall " +
              (dir / "wall.json").string() +
              " --windowed --window-width 320 --refine-ms 20 --renderer cpu --frames 3000 "
              "--script " +
              (dir / "script.json").string() + " --log " + log);
    ASSERT_EQ(r.exitCode, 0) << r.out;

    const auto keys = ofType(readLog(log), "key");
    ASSERT_EQ(keys.size(), 2u);
    EXPECT_EQ(keys[0]["channels"], nlohmann::json({0}));
    EXPECT_EQ(keys[0]["active"], 1);
    EXPECT_EQ(keys[1]["blend"], "max");

    // Before: green and magenta (red + blue) on the wall; after: green only, on both tiles.
    const auto a = voxwall::render::readPng(before), b = voxwall::render::readPng(after);
    ASSERT_EQ(a.width, b.width);
    int magentaBefore = 0, greenAfter[2] = {0, 0};
    for (int y = 0; y < b.height; ++y)
        for (int xx = 0; xx < b.width; ++xx) {
            const uint8_t *p = a.at(xx, y), *q = b.at(xx, y);
            magentaBefore += p[0] > 60 && p[2] > 60;
            ASSERT_LE(q[0], 2) << xx << "," << y;
            ASSERT_LE(q[2], 2) << xx << "," << y;
            greenAfter[xx * 2 / b.width] += q[1] > 60;
        }
    EXPECT_GT(magentaBefore, 100);
    EXPECT_GT(greenAfter[0], 100);  // node A's tile
    EXPECT_GT(greenAfter[1], 20);   // node B's tile: the green channel's far end
    fs::remove_all(dir);
}

}  // namespace
