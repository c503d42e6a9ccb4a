// HostileJsonCliTest.cpp — JSON files and render parameters as a hostile user writes them: each
// is one line naming the file or the flag with the documented exit status, at once and small, or
// (a large but valid transfer function) it works. Files are crafted at test time. Bounds are
// counted: the reader's depth and value counts (in its messages), the address space and CPU
// seconds the kernel lets the process use (ulimit -v / -t), never the wall clock.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"

namespace voxwall::test {
namespace {

namespace fs = std::filesystem;

// What the process may map (kB) and the CPU seconds it may use; `timeout` only turns a hang into
// a failure (exit 124) instead of a stuck test run.
std::string limited(const std::string& args, long kb = 4000000, int cpuSeconds = 60) {
    return "ulimit -v " + std::to_string(kb) + "; ulimit -t " + std::to_string(cpuSeconds) +
           "; timeout 300 " + std::string(VOXWALL_EXE) + " " + args + " 2>&1";
}

CliResult run(const std::string& command) {
    const auto s = runShellCommand(command);
    return {s.exitCode, s.out, ""};
}

// A small CPU render of `store` (quiet: only errors print); `extra` may name its own --wall.
std::string render(const std::string& store, const CliTempDir& t, const std::string& extra) {
    const std::string wall = extra.find("--wall") == std::string::npos ? "--wall desktop " : "";
    return "-q render " + store + " " + wall +
           "--scale 0.05 --renderer cpu --no-tile-images --out " + (t / "out") + " " + extra;
}

void writeText(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

std::string repeat(const std::string& s, size_t n) {
    std::string out;
    out.reserve(s.size() * n);
    for (size_t i = 0; i < n; ++i) out += s;
    return out;
}

TEST(HostileJsonCli, DeeplyNestedJsonIsExit4ForEveryRole) {
    // 10^6 '[' (2 MB): --tf was SIGSEGV (a recursive copy of the parsed document).
    CliTempDir t;
    const std::string store = phantomStore(t);
    const std::string deep = t / "deep.json";
    writeText(deep, repeat("[", 1000000));
    for (const std::string flag : {"--tf", "--view", "--camera-path", "--wall"}) {
        SCOPED_TRACE(flag);
        const auto r = run(limited(render(store, t, flag + " " + deep)));
        expectOneLineError(r, 4, deep);
        EXPECT_NE(r.out.find("JSON nested deeper than 64 levels"), std::string::npos) << r.out;
    }
}

TEST(HostileJsonCli, AZarrayOfMillionsOfEmptyObjectsStopsAtTheValueCount) {
    // N empty objects under the 16 MiB size limit: a parse quadratic in them would take 37 s for
    // 400k and over 60 s for 5M. Both stop at the 2^18th value, in a 2 GB address space and 20
    // CPU seconds; 200k parse, then the metadata is refused for what it lacks.
    CliTempDir t;
    for (const size_t n : {size_t(200000), size_t(400000), size_t(5000000)}) {
        SCOPED_TRACE(n);
        fs::remove_all(t.path / "a.zarr");
        fs::create_directories(t.path / "a.zarr");
        const std::string zarray = t / "a.zarr/.zarray";
        writeText(zarray, "{\"zarr_format\": 2, \"filters\": [" + repeat("{},", n - 1) + "{}]}");
        ASSERT_LT(fs::file_size(zarray), 16u << 20);
        const auto r = run(limited(
            "convert " + (t / "a.zarr") + " " + (t / "o.store") + " --no-progress", 2000000, 20));
        expectOneLineError(r, 4, zarray);
        EXPECT_EQ(r.out.find("JSON holds more than 262144 values") != std::string::npos,
                  n > (1u << 18))
            << r.out;
        EXPECT_FALSE(fs::exists(t / "o.store"));
    }
}

TEST(HostileJsonCli, AParaViewMapOfAMillionPointsWorks) {
    // 10^6 RGB points (short numbers: 15 MB): a parse quadratic in them would take over 60 s;
    // under 20 CPU seconds (some 2); the map's name reaches stats.json.
    CliTempDir t;
    const std::string store = phantomStore(t);
    const std::string tf = t / "big.json";
    {
        std::ofstream f(tf);
        const int n = 1000000;
        f << "[{\"Name\": \"million\", \"RGBPoints\": [";
        for (int i = 0; i < n; ++i) f << (i ? "," : "") << i << "," << (i % 2) << ",0.5,1";
        f << "]}]";
    }
    const auto r = run(limited(render(store, t, "--tf " + tf), 4000000, 20));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto stats = nlohmann::json::parse(std::ifstream(t.path / "out/stats.json"));
    EXPECT_EQ(stats["tf"], "million");
    // One point more than 2^20 in a list: refused, naming the file and the count.
    {
        std::ofstream f(tf);
        f << "{\"RGBPoints\": [";
        for (int i = 0; i <= (1 << 20); ++i) f << (i ? "," : "") << i << ",0,0,0";
        f << "]}";
    }
    const auto over = run(limited(render(store, t, "--tf " + tf), 4000000, 20));
    expectOneLineError(over, 4, tf);
    EXPECT_NE(over.out.find("has 1048577 points (at most 1048576)"), std::string::npos) << over.out;
}

TEST(HostileJsonCli, ATransferFunctionNameThatIsNotAStringIsExit4NamingTheFile) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    const std::string tf = t / "named.json";
    // Was exit 1 with nlohmann's "[json.exception.type_error.302] type must be string".
    writeText(tf, R"({"Name": {}, "RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1]})");
    const auto r = run(limited(render(store, t, "--tf " + tf)));
    expectOneLineError(r, 4, tf);
    EXPECT_NE(r.out.find("\"Name\" is not a string"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("json.exception"), std::string::npos) << r.out;
    writeText(tf, R"({"RGBPoints": [0, 0, 0, 0, 1, 1, 1, "x"]})");
    expectOneLineError(run(limited(render(store, t, "--tf " + tf))), 4, "non-number");
}

TEST(HostileJsonCli, ACameraPathOfABillionFramesIsRefusedBeforeAnyFrame) {
    // 75 bytes asking for 10^9 frames filled the disk with PNGs; 1e20 was reported as "frames
    // must be at least 1" (its conversion to int overflowed).
    CliTempDir t;
    const std::string store = phantomStore(t);
    const std::string path = t / "path.json";
    for (const auto& [frames, shown] :
         {std::pair{"1000000000", "1000000000"}, {"1e20", "1e+20"}, {"0", "0"}}) {
        SCOPED_TRACE(frames);
        writeText(path, std::string(R"([{"interacting": true, "frames": )") + frames + "}]");
        const auto r = run(limited(render(store, t, "--camera-path " + path)));
        expectOneLineError(r, 4, path);
        EXPECT_NE(r.out.find(std::string("'frames' is ") + shown +
                             ", not a whole number of frames in 1..100000"),
                  std::string::npos)
            << r.out;
        EXPECT_FALSE(fs::exists(t.path / "out/frames/frame_0000.png"));
    }
}

TEST(HostileJsonCli, TextureMbOutOfRangeIsExit2AndAValidOneSetsTheBudget) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    // 1e30 and 2^63 MiB wrapped the byte budget to 0 (a render of the coarsest level, exit 0).
    for (const std::string bad : {"1e30", "9223372036854775808", "nan", "inf", "0", "-1"}) {
        SCOPED_TRACE(bad);
        expectOneLineError(run(limited(render(store, t, "--texture-mb " + bad))), 2,
                           "--texture-mb");
    }
    const auto r = run(limited(render(store, t, "--texture-mb 0.5")));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto manifest = nlohmann::json::parse(std::ifstream(fs::path(store) / "manifest.json"));
    const uint64_t voxelBytes = manifest["sample_type"] == "uint8" ? 1 : 2;
    const auto stats = nlohmann::json::parse(std::ifstream(t.path / "out/stats.json"));
    EXPECT_EQ(stats["budget"].get<uint64_t>(), (uint64_t{1} << 19) / voxelBytes);
}

TEST(HostileJsonCli, ATooLargeScaleOfAWallIsRefusedBeforeRendering) {
    // hiperwall at --scale 4: 50 tiles of 10240x6400 (3.3 Gpx) ran 204 s to 7.8 GB, then "out of
    // memory". Under an 8 GB address space it is refused at once, saying why.
    CliTempDir t;
    const std::string store = phantomStore(t);
    const auto r = run(
        limited("render " + store + " --wall hiperwall --scale 4 --out " + (t / "out"), 8000000));
    expectOneLineError(r, 2, "--scale 4");
    EXPECT_NE(r.out.find("50 tiles of 10240x6400 pixels (3.28 Gpx)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("ulimit -v"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(t.path / "out/wall.png"));
    for (const std::string bad : {"nan", "0", "4.5", "-1"})
        expectOneLineError(run(limited(render(store, t, "--scale " + bad))), 2, "--scale");
}

TEST(HostileJsonCli, NumericRenderFlagsAreRangeChecked) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    for (const std::string flag :
         {"--samples nan", "--samples 17", "--opacity nan", "--opacity -1", "--opacity-unit 0",
          "--repeat 0", "--repeat 101", "--refine-ms nan", "--load-threads 5000", "--iso nan"})
        expectOneLineError(run(limited(render(store, t, flag))), 2, flag.substr(0, flag.find(' ')));
    // Channels named twice were merged silently; convert and --view refuse repeats.
    expectOneLineError(run(limited(render(store, t, "--channels 0,0"))), 2,
                       "--channels: channel 0 given twice");
    expectOneLineError(run(limited(render(store, t, "--channels 1 0 1"))), 2,
                       "--channels: channel 1 given twice");
}

}  // namespace
}  // namespace voxwall::test
