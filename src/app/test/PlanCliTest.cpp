// `voxwall plan` and `voxwall wall` as a user runs them: JSON output, tables, and error exits.
// The store is a manifest written in code (plan reads nothing else).
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/store/OctantPath.h"

using namespace voxwall;
namespace fs = std::filesystem;

namespace {

using PlanRun = test::CliResult;

PlanRun runPlanCli(const std::string& args, const fs::path& dir) {
    return test::runVoxwallSplit(args, dir);
}

class PlanCli : public ::testing::Test {
  protected:
    void SetUp() override {
        mDir = fs::temp_directory_path() / ("voxwall-plancli-" + std::to_string(::getpid()));
        fs::remove_all(mDir);
        fs::create_directories(mDir / "store");
        // 64^3, depth 2 (16^3 bricks), levels 2; all bricks stored; prefixBytes = level voxels.
        store::Manifest m;
        m.dims = {64, 64, 64};
        m.depth = 2;
        m.levels = 2;
        m.brickSize = store::brickSizeFor(m.dims, m.depth, m.levels);
        for (int64_t z = 0; z < 4; ++z)
            for (int64_t y = 0; y < 4; ++y)
                for (int64_t x = 0; x < 4; ++x) {
                    store::BrickRecord b;
                    b.index = {x, y, z};
                    b.path = store::octantPath(b.index, m.depth);
                    b.box = m.brickBox(b.index);
                    b.maxValue = 200;
                    for (int k = 0; k <= m.levels; ++k)
                        b.prefixBytes.push_back(uint64_t(toLevel(b.box, k).volume()));
                    m.bricks.push_back(b);
                }
        std::sort(m.bricks.begin(), m.bricks.end(),
                  [](auto& a, auto& b) { return a.path < b.path; });
        m.saveAtomic(mDir / "store");
    }
    void TearDown() override { fs::remove_all(mDir); }

    std::string store() const { return (mDir / "store").string(); }
    PlanRun run(const std::string& args) const { return runPlanCli(args, mDir); }
    fs::path mDir;
};

}  // namespace

TEST_F(PlanCli, JsonHasTheIssuesKeys) {
    const PlanRun r = run("plan " + store() + " --wall desktop --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key : {"tiles", "average_level", "percent_voxels", "budget"})
        EXPECT_TRUE(j.contains(key)) << key;
    ASSERT_EQ(j["tiles"].size(), 1u);
    const auto& t = j["tiles"][0];
    for (const char* key : {"col", "row", "node", "box", "level", "voxels", "bytes", "bricks"})
        EXPECT_TRUE(t.contains(key)) << key;
    // The desktop is wider than tall: the whole cube is on it at zoom 1.
    EXPECT_EQ(t["box"]["lo"], nlohmann::json({0, 0, 0}));
    EXPECT_EQ(t["box"]["hi"], nlohmann::json({64, 64, 64}));
    EXPECT_EQ(t["level"], 0);
    EXPECT_EQ(t["voxels"], 64 * 64 * 64);
    EXPECT_EQ(t["bricks"], 64);
    EXPECT_EQ(j["budget"], 1 << 24);
    EXPECT_EQ(j["average_level"], 0.0);
    EXPECT_EQ(j["percent_voxels"], 100.0);
}

TEST_F(PlanCli, BudgetAndLodFlags) {
    const PlanRun r = run("plan " + store() + " --wall desktop --budget 4k --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["budget"], 4096);
    EXPECT_EQ(j["tiles"][0]["level"], 2);  // 16^3 = 4096 fits
    EXPECT_EQ(j["tiles"][0]["voxels"], 4096);
    EXPECT_EQ(j["tiles"][0]["bytes"], 4096);
    const PlanRun s = run("plan " + store() + " --wall desktop --lod screen --json");
    ASSERT_EQ(s.exitCode, 0) << s.err;
    EXPECT_EQ(nlohmann::json::parse(s.out)["lod"], "screen");
}

TEST_F(PlanCli, HiperwallOffVolumeTilesHaveNullLevel) {
    // The cube spans the wall height at zoom 1, centred: the outer columns show nothing.
    const PlanRun r = run("plan " + store() + " --wall hiperwall --rotate 0,0,45 --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["tiles"].size(), 50u);
    int empty = 0;
    for (const auto& t : j["tiles"]) {
        if (t["col"] == 0 || t["col"] == 9) {
            EXPECT_TRUE(t["level"].is_null());
            EXPECT_TRUE(t["box"].is_null());
            EXPECT_EQ(t["bricks"], 0);
        }
        empty += t["level"].is_null();
    }
    EXPECT_GE(empty, 10);
    EXPECT_LT(empty, 50);
}

TEST_F(PlanCli, TableIsReadable) {
    const PlanRun r =
        run("plan " + store() + " --wall hiperwall --zoom 0.5 --projection perspective");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("average level"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(no data)"), std::string::npos) << r.out;
}

TEST_F(PlanCli, ViewFileAndFlagsOverIt) {
    std::ofstream(mDir / "view.json") << R"({"zoom": 0.1, "pan": [0.4, 0]})";
    const PlanRun r = run("plan " + store() + " --wall hiperwall --view " +
                          (mDir / "view.json").string() + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["view"]["zoom"], 0.1);
    const PlanRun f = run("plan " + store() + " --wall hiperwall --view " +
                          (mDir / "view.json").string() + " --zoom 3 --json");
    ASSERT_EQ(f.exitCode, 0) << f.err;
    EXPECT_EQ(nlohmann::json::parse(f.out)["view"]["zoom"], 3.0);
    EXPECT_EQ(nlohmann::json::parse(f.out)["view"]["pan"][0], 0.4);
}

TEST_F(PlanCli, ErrorsExitWithOneLine) {
    struct Case {
        std::string args;
        int code;
        std::string mention;
    };
    std::ofstream(mDir / "bad-wall.json")
        << R"({"layout": {"columns": 2, "rows": 1}, "resolution": {"width": 10, "height": 10},
        "nodes": [{"host": "a", "tiles": [{"column": 0, "row": 0}]}]})";
    std::ofstream(mDir / "bad-view.json") << R"({"zoom": -1})";
    const std::vector<Case> cases = {
        {"plan " + (mDir / "nope").string() + " --json", 3, "nope"},
        {"plan " + store() + " --wall nowall", 2, "nowall"},
        {"plan " + store() + " --wall " + (mDir / "bad-wall.json").string(), 4,
         "tile (1,0) is on no node"},
        {"plan " + store() + " --view " + (mDir / "bad-view.json").string(), 4, "zoom"},
        {"plan " + store() + " --zoom 0", 2, "--zoom"},
        {"plan " + store() + " --rotate 1,2", 2, "--rotate"},
        {"plan " + store() + " --pan x,1", 2, "--pan"},
        {"plan " + store() + " --budget lots", 2, "--budget"},
        {"plan " + store() + " --lod fine", 2, "--lod"},
        {"plan " + store() + " --projection fisheye", 2, "--projection"},
        {"wall " + (mDir / "bad-wall.json").string(), 4, "bad-wall.json: tile (1,0) is on no node"},
        {"wall nowall", 2, "neither a preset"},
    };
    for (const auto& c : cases) {
        const PlanRun r = run(c.args);
        EXPECT_EQ(r.exitCode, c.code) << c.args << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << ": " << r.err;
        EXPECT_NE(r.err.find(c.mention), std::string::npos) << c.args << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << c.args;
    }
}

TEST_F(PlanCli, WallCommandPrintsAndRoundTrips) {
    const PlanRun r = run("wall hiperwall");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("10 x 5 tiles of 2560 x 1600 px"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("204.8 Mpx"), std::string::npos) << r.out;
    const PlanRun j = run("wall hiperwall --json");
    ASSERT_EQ(j.exitCode, 0) << j.err;
    std::ofstream(mDir / "copy.json") << j.out;
    const PlanRun again = run("wall " + (mDir / "copy.json").string() + " --json");
    ASSERT_EQ(again.exitCode, 0) << again.err;
    EXPECT_EQ(nlohmann::json::parse(again.out), nlohmann::json::parse(j.out));
}

TEST_F(PlanCli, AgreesWithAConvertedStore) {
    // A real store: 40x24x16 uint8, non-zero only for x >= 20 (the left bricks are not stored).
    std::vector<char> raw(40 * 24 * 16, 0);
    for (int z = 0; z < 16; ++z)
        for (int y = 0; y < 24; ++y)
            for (int x = 20; x < 40; ++x)
                raw[size_t((z * 24 + y) * 40 + x)] = char(1 + (x + y + z) % 200);
    std::ofstream(mDir / "vol.raw", std::ios::binary)
        .write(raw.data(), std::streamsize(raw.size()));
    const std::string conv = (mDir / "conv").string();
    const PlanRun c =
        run("convert " + (mDir / "vol.raw").string() + " " + conv +
            " --dims 40,24,16 --type uint8 --depth 2 --levels 2 --no-progress --threads 1");
    ASSERT_EQ(c.exitCode, 0) << c.err;
    const store::Manifest m = store::Manifest::load(conv);
    const PlanRun r = run("plan " + conv + " --wall desktop --budget 512 --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto t = nlohmann::json::parse(r.out)["tiles"][0];
    // The whole volume is on the desktop, but only the stored bricks count.
    uint64_t bytes = 0;
    int64_t loX = 1 << 30;
    for (const auto& b : m.bricks) {
        bytes += b.prefixBytes.at(size_t(t["level"].get<int>()));
        loX = std::min(loX, b.box.lo.x);
    }
    EXPECT_EQ(t["bricks"], m.bricks.size());
    EXPECT_EQ(t["bytes"], bytes);
    EXPECT_EQ(t["box"]["lo"][0], loX);
    EXPECT_EQ(loX, 12);  // bricks are 12 wide (10 rounded up to 4): [0,12) is empty, not stored
    EXPECT_EQ(t["box"]["hi"], nlohmann::json({40, 24, 16}));
    EXPECT_LE(t["voxels"].get<int64_t>(), 512);
}
