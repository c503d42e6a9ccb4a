// The store commands as a user runs them: convert, info, extract, and every error case.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"

using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

// A 13x7x30 uint16 raw volume: v = (x + 3y + 5z) * 97 mod 65536, zero outside a slab.
std::vector<unsigned char> rawVolume16(bool bigEndian) {
    std::vector<unsigned char> b;
    for (int z = 0; z < 30; ++z)
        for (int y = 0; y < 7; ++y)
            for (int x = 0; x < 13; ++x) {
                const unsigned v =
                    (z >= 3 && z < 25) ? unsigned((x + 3 * y + 5 * z) * 97) & 0xffff : 0;
                if (bigEndian) {
                    b.push_back((unsigned char)(v >> 8));
                    b.push_back((unsigned char)(v & 0xff));
                } else {
                    b.push_back((unsigned char)(v & 0xff));
                    b.push_back((unsigned char)(v >> 8));
                }
            }
    return b;
}

}  // namespace

TEST(StoreCli, RawRoundTripIsByteEqualBothEndiannesses) {
    CliTempDir t;
    const auto le = rawVolume16(false);
    writeBytes(t / "le.raw", le);
    writeBytes(t / "be.raw", rawVolume16(true));
    auto r = runVoxwall("convert " + (t / "le.raw") + " " + (t / "le.store") +
                        " --dims 13,7,30 --type uint16 --depth 2 --levels 2 --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = runVoxwall("convert " + (t / "be.raw") + " " + (t / "be.store") +
                   " --dims 13,7,30 --type uint16 --big-endian --depth 2 --levels 2 --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    for (const char* s : {"le.store", "be.store"}) {
        r = runVoxwall("extract " + (t / s) + " " + (t / (std::string(s) + ".raw")) + " --level 0");
        ASSERT_EQ(r.exitCode, 0) << r.out;
        EXPECT_EQ(readBytes(t / (std::string(s) + ".raw")), le) << s;
    }
}

TEST(StoreCli, InfoJsonHasTheDocumentedKeys) {
    CliTempDir t;
    writeBytes(t / "v.raw", rawVolume16(false));
    ASSERT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                         " --dims 13,7,30 --type uint16 --depth 2 --levels 2 --no-progress")
                  .exitCode,
              0);
    auto r = runVoxwall("info " + (t / "s") + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["dims"], nlohmann::json({13, 7, 30}));
    EXPECT_EQ(j["sample_type"], "uint16");
    EXPECT_EQ(j["depth"], 2);
    EXPECT_EQ(j["levels"], 2);
    EXPECT_EQ(j["brick_size"], nlohmann::json({4, 4, 8}));  // ceil(dim/4) rounded up to 4
    EXPECT_EQ(j["bricks_total"], 64);
    EXPECT_EQ(j["bytes_raw"], 13 * 7 * 30 * 2);
    // z in [3,25) holds data: brick layers z 0-7, 8-15, 16-23, 24-31 all touch it; x bricks 0..3
    // (x 12 only in brick 3), y bricks 0,1 (y < 8): 4 * 2 * 4 = 32 stored.
    EXPECT_EQ(j["bricks_stored"], 32);
    uint64_t files = 0;
    for (auto& e : fs::directory_iterator(t.path / "s/bricks")) files += fs::file_size(e.path());
    EXPECT_EQ(j["bytes_stored"], files);
    ASSERT_EQ(j["bytes_per_level"].size(), 3u);
    EXPECT_EQ(j["bytes_per_level"][0], files);
    EXPECT_LT(j["bytes_per_level"][2], j["bytes_per_level"][1]);
    r = runVoxwall("info " + (t / "s"));
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_NE(r.out.find("lossless"), std::string::npos);
}

TEST(StoreCli, ExtractBoxAtLevelAndNifti) {
    CliTempDir t;
    const auto raw = rawVolume16(false);
    writeBytes(t / "v.raw", raw);
    ASSERT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                         " --dims 13,7,30 --type uint16 --depth 2 --levels 2 --no-progress")
                  .exitCode,
              0);
    // Level 0 box: exact sub-array.
    auto r = runVoxwall("extract " + (t / "s") + " " + (t / "box.raw") +
                        " --level 0 --box 2,1,4,9,6,27");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto box = readBytes(t / "box.raw");
    ASSERT_EQ(box.size(), size_t(7 * 5 * 23 * 2));
    size_t i = 0;
    bool same = true;
    for (int z = 4; z < 27; ++z)
        for (int y = 1; y < 6; ++y)
            for (int x = 2; x < 9; ++x, i += 2) {
                const size_t s = size_t(((z * 7 + y) * 13 + x) * 2);
                same = same && box[i] == raw[s] && box[i + 1] == raw[s + 1];
            }
    EXPECT_TRUE(same);
    // Level 1, whole volume: ceil(dim/2) voxels.
    r = runVoxwall("extract " + (t / "s") + " " + (t / "l1.raw") + " --level 1");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(fs::file_size(t / "l1.raw"), size_t(7 * 4 * 15 * 2));
    // NIfTI output: 352-byte header + data, dims in the header.
    r = runVoxwall("extract " + (t / "s") + " " + (t / "l1.nii") + " --level 1");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto nii = readBytes(t / "l1.nii");
    ASSERT_EQ(nii.size(), 352u + 7 * 4 * 15 * 2);
    EXPECT_EQ(nii[42] | (nii[43] << 8), 7);
    EXPECT_EQ(nii[44] | (nii[45] << 8), 4);
    EXPECT_EQ(nii[46] | (nii[47] << 8), 15);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(&nii[344]), 3), "n+1");
    EXPECT_TRUE(std::equal(nii.begin() + 352, nii.end(), readBytes(t / "l1.raw").begin()));
}

TEST(StoreCli, InputErrorsAreOneLineWithTheFile) {
    CliTempDir t;
    writeBytes(t / "v.raw", rawVolume16(false));
    // Missing input.
    expectOneLineError(
        runVoxwall("convert " + (t / "nope.raw") + " " + (t / "s") + " --dims 2,2,2"), 3,
        "nope.raw");
    // Sizes disagree with the file (truncated / wrong dims).
    expectOneLineError(
        runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") + " --dims 13,7,31 --type uint16"),
        4, "v.raw");
    // Unsupported sample type.
    expectOneLineError(
        runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") + " --dims 13,7,30 --type float64"),
        2, "--type");
    // Bad option values.
    expectOneLineError(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") + " --dims 13,x,30"),
                       2, "--dims");
    expectOneLineError(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                                  " --dims 13,7,30 --type uint16 --depth 13"),
                       2, "--depth");
    // Unknown format.
    writeBytes(t / "mystery.bin", {1, 2, 3, 4});
    expectOneLineError(runVoxwall("convert " + (t / "mystery.bin") + " " + (t / "s")), 4,
                       "mystery.bin");
    // No store was left behind by any of these.
    EXPECT_FALSE(fs::exists(t.path / "s"));
}

TEST(StoreCli, OutputErrors) {
    CliTempDir t;
    writeBytes(t / "v.raw", rawVolume16(false));
    const std::string conv = "convert " + (t / "v.raw") + " " + (t / "s") +
                             " --dims 13,7,30 --type uint16 --no-progress";
    ASSERT_EQ(runVoxwall(conv).exitCode, 0);
    // Existing store refused, replaced with --force.
    expectOneLineError(runVoxwall(conv), 3, (t / "s"));
    EXPECT_EQ(runVoxwall(conv + " --force").exitCode, 0);
    // Unwritable output location.
    expectOneLineError(runVoxwall("convert " + (t / "v.raw") +
                                  " /proc/voxwall-store --dims 13,7,30 --type uint16"),
                       3, "/proc/voxwall-store");
    // Extract: existing output, bad level, bad box, unwritable output.
    writeBytes(t / "exists.raw", {0});
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "exists.raw") + " --level 0"),
                       3, "exists.raw");
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "o.raw") + " --level 9"), 2,
                       "--level");
    expectOneLineError(
        runVoxwall("extract " + (t / "s") + " " + (t / "o.raw") + " --level 0 --box 0,0,0,99,1,1"),
        2, "--box");
    expectOneLineError(runVoxwall("extract " + (t / "s") + " /proc/nope/o.raw --level 0"), 3,
                       "/proc/nope/o.raw");
}

TEST(StoreCli, StoreErrors) {
    CliTempDir t;
    // Not a store / incomplete store.
    expectOneLineError(runVoxwall("info " + (t / "missing")), 3, "missing");
    fs::create_directories(t.path / "half/bricks");
    expectOneLineError(runVoxwall("info " + (t / "half")), 4, "manifest.json");
    // A corrupt and a truncated brick at extract.
    writeBytes(t / "v.raw", rawVolume16(false));
    ASSERT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                         " --dims 13,7,30 --type uint16 --depth 1 --no-progress")
                  .exitCode,
              0);
    fs::path brick;
    for (auto& e : fs::directory_iterator(t.path / "s/bricks")) brick = e.path();
    auto bytes = readBytes(brick);
    auto bad = bytes;
    for (size_t i = 60; i < 80 && i < bad.size(); ++i) bad[i] ^= 0xa5;
    writeBytes(brick, bad);
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "o.raw") + " --level 0"), 4,
                       brick.filename().string());
    bytes.resize(bytes.size() - 7);
    writeBytes(brick, bytes);
    expectOneLineError(runVoxwall("extract " + (t / "s") + " " + (t / "o.raw") + " --level 0"), 4,
                       brick.filename().string());
    EXPECT_FALSE(fs::exists(t.path / "o.raw"));
    // A manifest that is not JSON.
    std::ofstream(t.path / "s/manifest.json") << "{ nope";
    expectOneLineError(runVoxwall("info " + (t / "s")), 4, "manifest.json");
}

TEST(StoreCli, DemoConvertsThePhantom) {
    CliTempDir t;
    auto r = runVoxwall("demo --out " + (t / "demo") + " --size 48");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = runVoxwall("info " + (t / "demo/phantom.store") + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["dims"], nlohmann::json({48, 48, 48}));
    EXPECT_LT(j["bytes_stored"].get<double>(), j["bytes_raw"].get<double>());
}

TEST(StoreCli, ProgressIsPlainLinesWhenNotATerminal) {
    CliTempDir t;
    writeBytes(t / "v.raw", rawVolume16(false));
    auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                        " --dims 13,7,30 --type uint16 --depth 2");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    // Not a terminal (a pipe): no carriage-return bar, one line per step ending at 100%.
    EXPECT_EQ(r.out.find('\r'), std::string::npos);
    EXPECT_NE(r.out.find("convert: 100%"), std::string::npos) << r.out;
    r = runVoxwall("convert " + (t / "v.raw") + " " + (t / "s2") +
                   " --dims 13,7,30 --type uint16 --no-progress");
    EXPECT_EQ(r.out.find("convert:"), std::string::npos) << r.out;
}

// A store whose bricks' coarsest level (level 0 here, 81 x 80 x 49 voxels) is above 64^3: one
// level above the bricks, listed by info and read by extract like any other.
TEST(StoreCli, LevelsAboveTheBricksAreListedAndExtracted) {
    CliTempDir t;
    std::vector<unsigned char> v(size_t(81) * 80 * 49);
    for (size_t i = 0; i < v.size(); ++i) v[i] = (unsigned char)((i * 7) % 251);
    writeBytes(t / "v.raw", v);
    auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                        " --dims 81,80,49 --type uint8 --depth 1 --levels 0 --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = runVoxwall("info " + (t / "s") + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["levels"], 1);
    EXPECT_EQ(j["brick_levels"], 0);
    EXPECT_EQ(j["upper_levels"], 1);
    EXPECT_EQ(j["level_dims"][1], nlohmann::json::array({41, 40, 25}));
    EXPECT_EQ(j["files"], j["bricks_stored"].get<int>() + 2);  // level 1: 64 x 64 x 16 bricks
    r = runVoxwall("info " + (t / "s"));
    EXPECT_NE(r.out.find("levels       0..1: 0..0 inside the bricks, 1 above them"),
              std::string::npos)
        << r.out;
    r = runVoxwall("extract " + (t / "s") + " " + (t / "l1.raw") + " --level 1");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(readBytes(t / "l1.raw").size(), size_t(41) * 40 * 25);
    r = runVoxwall("extract " + (t / "s") + " " + (t / "l2.raw") + " --level 2");
    EXPECT_EQ(r.exitCode, 2) << r.out;
    EXPECT_NE(r.out.find("levels 0..1"), std::string::npos) << r.out;
}
