// CLI tests of `voxwall view --remote` under Xvfb: the printed address, a POST that moves the
// wall (the next refined screenshot differs, the log records the change in one frame state),
// requests without the token or with bad bodies that change nothing, and the option's errors.

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/render/Image.h"
#include "voxwall/test/HttpClient.h"
#include "voxwall/test/TestWalls.h"
#include "voxwall/test/ViewLog.h"
#include "voxwall/test/XvfbServer.h"

using namespace voxwall::test;
using nlohmann::json;

namespace {

const std::string kToken = "remote-test-token-0123456789";

/// GET /api/state until `until` holds for it (or about 60 s pass); the last state read.
template <class Pred>
json pollState(int port, const std::atomic<bool>& ended, Pred until) {
    json st;
    for (int i = 0; i < 600 && !ended; ++i) {
        const std::string r =
            roundTrip(port, request("GET", "/api/state", bearerHeader(kToken)), 2000);
        if (status(r) == 200) {
            st = json::parse(body(r), nullptr, false);
            if (!st.is_discarded() && st.is_object() && st.contains("view") && until(st)) return st;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return st;
}

}  // namespace

TEST(RemoteCli, APostMovesTheWallAndRequestsWithoutTheTokenChangeNothing) {
    XvfbServer x;
    ASSERT_FALSE(x.display().empty()) << "Xvfb did not start (is it installed?)";
    ::setenv("DISPLAY", x.display().c_str(), 1);
    ::setenv("LP_NUM_THREADS", "1", 1);
    CliTempDir dir;
    ASSERT_EQ(
        runVoxwall("synth " + dir / "p.nii" + " --dims 32,32,32 --kind shepp-logan --no-progress")
            .exitCode,
        0);
    ASSERT_EQ(runVoxwall("convert " + dir / "p.nii" + " " + dir / "p.store" +
                         " --depth 2 --levels 2 --no-progress")
                  .exitCode,
              0);
    std::ofstream(dir / "wall.json")
        << testWallJson("test-2x1", 2, 1, 160, 100, {{"localhost", {{0, 0, 0}, {1, 0, 1}}}});
    std::ofstream(dir / "token") << kToken << "\n";
    // The script holds the viewer until the remote's one good change was applied.
    std::ofstream(dir / "script.json") << R"({"events": [
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + dir / "before.png" +
                                              R"("},
  {"type": "wait", "until": "remote", "count": 1, "timeout": 60},
  {"type": "wait", "until": "refined", "timeout": 60},
  {"type": "screenshot", "file": ")" + dir / "after.png" +
                                              R"("},
  {"type": "quit", "after": 1}]})";
    const int port = freePort();
    ASSERT_GT(port, 0);
    CliResult r;
    std::atomic<bool> ended{false};
    std::thread viewer([&] {
        r = runVoxwall("view " + dir / "p.store" + " --wall " + dir / "wall.json" +
                       " --window-width 320 --refine-ms 20 --renderer cpu --frames 20000"
                       " --script " +
                       dir / "script.json" + " --log " + dir / "log.jsonl" + " --remote " +
                       std::to_string(port) + " --remote-token-file " + dir / "token");
        ended = true;
    });
    const json before = pollState(port, ended, [](const json& s) { return s["refined"] == true; });
    // The script's first screenshot is on file before anything changes.
    for (int i = 0; i < 600 && !ended && !std::filesystem::exists(dir / "before.png"); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    // Without the token, with a wrong one, bad bodies: refused, nothing queued.
    const std::string post = R"({"rotate": [0, 90, 0]})";
    EXPECT_EQ(status(roundTrip(port, request("POST", "/api/state", "", post))), 401);
    EXPECT_EQ(status(roundTrip(port, request("POST", "/api/state?token=x" + kToken, "", post))),
              401);
    const std::string unknown = roundTrip(port, request("POST", "/api/state", bearerHeader(kToken),
                                                        R"({"rotate": [0, 90, 0], "spin": 1})"));
    EXPECT_EQ(status(unknown), 400);
    EXPECT_EQ(body(unknown), "request: unknown key 'spin'\n");
    EXPECT_EQ(status(roundTrip(port, request("POST", "/api/state", bearerHeader(kToken), "{{"))),
              400);
    const std::string ok =
        roundTrip(port, request("POST", "/api/state", bearerHeader(kToken), post));
    EXPECT_EQ(status(ok), 202) << ok;
    const json after = pollState(port, ended, [](const json& s) { return s["applied"] == 1; });
    viewer.join();
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("remote: http://127.0.0.1:" + std::to_string(port) + "/?token=" + kToken),
              std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("remote: 401 for POST /api/state from 127.0.0.1"), std::string::npos);

    EXPECT_EQ(before["view"]["rotate"], json({0.0, 0.0, 0.0}));
    EXPECT_EQ(after["view"]["rotate"], json({0.0, 90.0, 0.0}));
    ASSERT_EQ(before["tiles"].size(), 2u);
    EXPECT_EQ(before["wall"]["tiles"].size(), 2u);
    // Exactly one change reached the loop, in one frame state.
    const auto remote = ofType(readLog(dir / "log.jsonl"), "remote");
    ASSERT_EQ(remote.size(), 1u);
    EXPECT_EQ(remote[0]["id"], 1);
    // The wall drew the new view: a quarter turn about y of the phantom changes the picture.
    const auto a = voxwall::render::readPng(dir / "before.png");
    const auto b = voxwall::render::readPng(dir / "after.png");
    ASSERT_EQ(a.width, b.width);
    int changed = 0;
    for (size_t i = 0; i < a.rgba.size(); i += 4) changed += a.rgba[i] != b.rgba[i];
    EXPECT_GT(changed, 200);
}

TEST(RemoteCli, BadRemoteOptionsAreOneLine) {
    CliTempDir dir;
    ASSERT_EQ(runVoxwall("synth " + dir / "p.nii" + " --dims 16,16,16 --no-progress").exitCode, 0);
    ASSERT_EQ(
        runVoxwall("convert " + dir / "p.nii" + " " + dir / "p.store" + " --no-progress").exitCode,
        0);
    const auto port = runVoxwall("view " + dir / "p.store" + " --remote host:99999");
    EXPECT_EQ(port.exitCode, 2);
    EXPECT_EQ(port.out,
              "voxwall: error: --remote: 'host:99999' is not [HOST:]PORT (PORT 0..65535)\n");
    std::ofstream(dir / "short") << "abc\n";
    const auto token = runVoxwall("view " + dir / "p.store" +
                                  " --remote 8080 --remote-token-file " + dir / "short");
    EXPECT_EQ(token.exitCode, 4);
    EXPECT_EQ(token.out, "voxwall: error: " + dir / "short" +
                             ": the token must be 16 to 256 characters of A-Z a-z 0-9 - _ . ~\n");
}
