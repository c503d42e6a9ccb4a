// voxwall hostfile and the cluster options of voxwall render, as a user runs them without
// mpirun: hostfiles from wall configs, a camera path in one process, and the error cases.
// (Multi-rank runs are the cluster module's mpi tests.)
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"

using namespace voxwall::test;
namespace fs = std::filesystem;

TEST(ClusterCli, HostfileListsTheFrontEndThenTheNodes) {
    const auto r = runVoxwall("hostfile hiperwall --front-end fe");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("-np 26"), std::string::npos) << r.out;
    EXPECT_LT(r.out.find("fe slots=1"), r.out.find("node00 slots=1")) << r.out;
    CliTempDir t;
    const auto w = runVoxwall("hostfile hiperwall --out " + (t / "hosts"));
    ASSERT_EQ(w.exitCode, 0) << w.out;
    EXPECT_TRUE(fs::exists(t.path / "hosts"));
    expectOneLineError(runVoxwall("hostfile nowall"), 2, "nowall");
}

TEST(ClusterCli, CameraPathInOneProcessWritesFramesAndStats) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    std::ofstream(t.path / "path.json") << R"([
        {"interacting": true, "frames": 2, "to": {"rotate": [0, 30, 0]}},
        {"until": "refined"}
    ])";
    const auto r = runVoxwall(
        "-q render " + store + " --wall hiperwall --scale 0.02 --budget 4k --fallback-budget 512 " +
        "--camera-path " + (t / "path.json") + " --refine-ms 0 --out " + (t / "out"));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto s = nlohmann::json::parse(std::ifstream(t.path / "out/stats.json"));
    EXPECT_EQ(s["ranks"], 1);
    const int frames = s["frame_count"];
    EXPECT_GE(frames, 4);
    EXPECT_EQ(s["frames"].size(), size_t(frames));
    EXPECT_TRUE(s["frames"][0]["interacting"].get<bool>());
    EXPECT_TRUE(s["frames"][frames - 1]["full_detail"].get<bool>());
    EXPECT_TRUE(fs::exists(t.path / "out/frames/frame_0000.png"));
    EXPECT_TRUE(fs::exists(t.path / "out/wall.png"));
    EXPECT_TRUE(fs::exists(t.path / "out/tile_4_2.png"));
}

TEST(ClusterCli, CameraPathErrorsAreOneLine) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    const std::string base =
        "-q render " + store + " --wall hiperwall --scale 0.02 --out " + (t / "out") + " ";
    expectOneLineError(runVoxwall(base + "--camera-path " + (t / "none.json")), 3, "none.json");
    std::ofstream(t.path / "bad.json") << R"([{"frames": 2, "to": {"zoom": 2}}])";
    expectOneLineError(runVoxwall(base + "--camera-path " + (t / "bad.json")), 4, "segment 0");
    expectOneLineError(runVoxwall(base + "--refine-ms -5 --camera-path " + (t / "bad.json")), 2,
                       "--refine-ms");
}
