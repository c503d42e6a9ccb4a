// RemoteViewMpiTest.cpp — `mpirun -np 3 voxwall view --remote` on its own Xvfb: rank 0 serves the
// web remote, and a POST that turns a channel off goes into one frame state, which both render
// nodes draw: the next refined screenshot has the channel gone on node A's tile and node B's.
// Label "mpi".
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "MpiTestUtil.h"
#include "voxwall/render/Image.h"
#include "voxwall/test/HttpClient.h"
#include "voxwall/test/ViewLog.h"
#include "voxwall/test/XvfbServer.h"

namespace {

namespace fs = std::filesystem;
using namespace voxwall::test;
using nlohmann::json;

const std::string kToken = "mpi-remote-token-0123456789";

class RemoteViewMpi : public TwoChannelViewTest {
  protected:
    RemoteViewMpi() : TwoChannelViewTest("remote-mpi") {}
};

TEST_F(RemoteViewMpi, APostReachesBothNodesInOneFrameState) {
    std::ofstream(dir / "token") << kToken;
    std::ofstream(dir / "script.json") << R"({"events": [
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + before +
                                              R"("},
  {"type": "wait", "until": "remote", "count": 1, "timeout": 60},
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + after + R"("},
  {"type": "quit"}]})";
    const std::string log = (dir / "log.jsonl").string();
    const int port = freePort();
    ASSERT_GT(port, 0);
    ShellResult r;
    std::thread job([&] {
        r = shell(mpirun(3, "-x DISPLAY=" + x.display()) + kExe + " view " + store + " --wall " +
                  (dir / "wall.json").string() +
                  " --windowed --window-width 320 --refine-ms 20 --renderer cpu --frames 20000 "
                  "--script " +
                  (dir / "script.json").string() + " --log " + log + " --remote " +
                  std::to_string(port) + " --remote-token-file " + (dir / "token").string());
    });
    // Once the first refined picture is on file, the change.
    for (int i = 0; i < 600 && !fs::exists(before); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string posted = roundTrip(
        port, request("POST", "/api/state", bearerHeader(kToken), R"({"channels": [0]})"));
    job.join();
    ASSERT_EQ(status(posted), 202) << posted << r.out;
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("remote: http://127.0.0.1:" + std::to_string(port) + "/?token=" + kToken),
              std::string::npos);

    // The change was applied once, before one frame state went to the nodes.
    const auto events = readLog(log);
    const auto remote = ofType(events, "remote");
    ASSERT_EQ(remote.size(), 1u);
    EXPECT_EQ(remote[0]["id"], 1);

    // Before: green and magenta; after: green only, on both nodes' tiles.
    const auto a = voxwall::render::readPng(before), b = voxwall::render::readPng(after);
    ASSERT_EQ(a.width, b.width);
    int magentaBefore = 0, magentaAfter = 0, greenAfter[2] = {0, 0};
    for (int y = 0; y < b.height; ++y)
        for (int xx = 0; xx < b.width; ++xx) {
            const uint8_t *p = a.at(xx, y), *q = b.at(xx, y);
            magentaBefore += p[0] > 60 && p[2] > 60;
            magentaAfter += q[0] > 2 || q[2] > 2;
            greenAfter[xx * 2 / b.width] += q[1] > 60;
        }
    EXPECT_GT(magentaBefore, 100);
    EXPECT_EQ(magentaAfter, 0);
    EXPECT_GT(greenAfter[0], 100);  // node A's tile
    EXPECT_GT(greenAfter[1], 20);   // node B's tile
    fs::remove_all(dir);
}

}  // namespace
