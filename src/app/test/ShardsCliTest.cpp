// `convert --layout files|shards` as a user runs it: the same extracted voxels and the same
// wall plan from both layouts, `info`'s layout line, and a damaged shard as one line, exit 4.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"

using namespace voxwall;
using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

// 96 x 80 x 72 uint8: a ramp with a hole, so that bricks everywhere are stored and some not.
std::vector<unsigned char> rampVolume() {
    std::vector<unsigned char> v(96 * 80 * 72);
    for (size_t z = 0; z < 72; ++z)
        for (size_t y = 0; y < 80; ++y)
            for (size_t x = 0; x < 96; ++x) {
                const bool hole = x > 20 && x < 50 && y > 10 && y < 40;
                v[(z * 80 + y) * 96 + x] =
                    hole ? 0 : (unsigned char)(1 + (x * 3 + y * 5 + z) % 250);
            }
    return v;
}

}  // namespace

TEST(ShardsCli, BothLayoutsExtractAndPlanTheSame) {
    CliTempDir t;
    const auto v = rampVolume();
    writeBytes(t / "v.raw", v);
    for (const char* layout : {"files", "shards"}) {
        const auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / layout) +
                                  " --dims 96,80,72 --type uint8 --depth 5 --levels 2 "
                                  "--no-progress --layout " +
                                  layout);
        ASSERT_EQ(r.exitCode, 0) << r.out;
        const auto e = runVoxwall("extract " + (t / layout) + " " +
                                  (t / (std::string(layout) + ".raw")) + " --level 0");
        ASSERT_EQ(e.exitCode, 0) << e.out;
        EXPECT_EQ(readBytes(t / (std::string(layout) + ".raw")), v) << layout;
    }
    const auto info = runVoxwall("info " + (t / "shards"));
    EXPECT_NE(info.out.find("layout       shards: 8 shard files of up to 16^3 bricks"),
              std::string::npos)
        << info.out;
    EXPECT_NE(runVoxwall("info " + (t / "files")).out.find("layout       files"),
              std::string::npos);
    auto plan = [&](const char* layout) {
        const auto r = runVoxwallSplit(
            "plan " + (t / layout) + " --wall hiperwall --rotate 20,30,0 --json", t.path);
        EXPECT_EQ(r.exitCode, 0) << r.err;
        return nlohmann::json::parse(r.out)["tiles"];
    };
    const auto files = plan("files"), shards = plan("shards");
    int bricks = 0;
    for (const auto& tile : files) bricks += tile["bricks"].get<int>();
    EXPECT_GT(bricks, 0);
    EXPECT_EQ(files, shards);
}

TEST(ShardsCli, ADamagedShardIsOneLineExitFour) {
    CliTempDir t;
    writeBytes(t / "v.raw", rampVolume());
    ASSERT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                         " --dims 96,80,72 --type uint8 --depth 5 --levels 2 --no-progress "
                         "--layout shards")
                  .exitCode,
              0);
    const fs::path shard = fs::path(t / "s") / "bricks" / "s-1-1-1.vxs";
    auto bytes = readBytes(shard);
    ASSERT_GT(bytes.size(), 64u);
    bytes.resize(bytes.size() - 7);
    writeBytes(shard, bytes);
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "out.raw") + " --level 0"), 4,
                       "s-1-1-1.vxs");
}

TEST(ShardsCli, ADamagedLevelAboveTheBricksIsOneLineExitFour) {
    // No wavelet levels: level 1 (48 x 40 x 36, 3 bricks of 64 x 64 x 16 or less) is above the
    // bricks, packed in bricks/u1.vxs.
    CliTempDir t;
    writeBytes(t / "v.raw", rampVolume());
    ASSERT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                         " --dims 96,80,72 --type uint8 --depth 3 --levels 0 --no-progress "
                         "--layout shards")
                  .exitCode,
              0);
    const auto info = runVoxwall("info " + (t / "s"));
    EXPECT_NE(info.out.find("3 brick(s) of its own"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find("1 above them; 3 files"), std::string::npos) << info.out;
    const fs::path level = fs::path(t / "s") / "bricks" / "u1.vxs";
    auto bytes = readBytes(level);
    ASSERT_GT(bytes.size(), 64u);
    bytes[bytes.size() - 16] = 0xff;  // the footer's brick count
    writeBytes(level, bytes);
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "out.raw") + " --level 1"), 4,
                       "u1.vxs");
    ASSERT_EQ(runVoxwall("extract " + (t / "s") + " " + (t / "out.raw") + " --level 0").exitCode,
              0);
}
