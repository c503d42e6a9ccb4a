// voxwall render as a user runs it: the files it writes, a subset of tiles, the MRI head, and
// every error case (one line, the right exit code, never a signal).
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/render/Image.h"

using namespace voxwall::test;
namespace fs = std::filesystem;

TEST(RenderCli, HiperwallWritesTilesMosaicsAndStats) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    const auto r =
        runVoxwall("-q render " + store + " --wall hiperwall --scale 0.02 --out " + (t / "out"));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("wall.png"), std::string::npos) << r.out;
    for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 10; ++col)
            EXPECT_TRUE(
                fs::exists(t.path / "out" /
                           ("tile_" + std::to_string(col) + "_" + std::to_string(row) + ".png")));
    const auto tile = voxwall::render::readPng(t.path / "out/tile_4_2.png");
    EXPECT_EQ(tile.width, 51);  // 2560 * 0.02
    EXPECT_EQ(tile.height, 32);
    const auto wall = voxwall::render::readPng(t.path / "out/wall.png");
    EXPECT_LE(wall.width, 4096);
    EXPECT_GT(wall.width, 10 * 51);  // bezels between the tiles
    const auto levels = voxwall::render::readPng(t.path / "out/levels.png");
    EXPECT_GT(levels.height, wall.height);  // the legend
    const auto j = nlohmann::json::parse(readBytes(t.path / "out/stats.json"));
    ASSERT_EQ(j["tiles"].size(), 50u);
    int withData = 0;
    for (const auto& tj : j["tiles"]) {
        for (const char* key : {"col", "row", "level", "box", "voxels", "clip_ms", "load_ms",
                                "upload_ms", "render_ms"})
            EXPECT_TRUE(tj.contains(key)) << key;
        withData += !tj["level"].is_null();
    }
    EXPECT_GT(withData, 4);
    EXPECT_LT(withData, 50);  // the phantom spans the wall height, not its width
}

TEST(RenderCli, TileSubsetMethodsAndModes) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    for (const char* opts :
         {"--method slice --mode composite --tf hot", "--method raycast --mode mip",
          "--method raycast --mode iso --rotate 20,30,0", "--method slice --mode iso --fallback",
          "--projection perspective --window-level 120,80 --tf ct-soft"}) {
        const auto r = runVoxwall("-q render " + store +
                                  " --wall hiperwall --scale 0.03 --tiles 4,2 5,2 --out " +
                                  (t / "sub") + " " + opts);
        ASSERT_EQ(r.exitCode, 0) << opts << ": " << r.out;
        const auto j = nlohmann::json::parse(readBytes(t.path / "sub/stats.json"));
        ASSERT_EQ(j["tiles"].size(), 2u) << opts;
        EXPECT_FALSE(j["tiles"][0]["level"].is_null()) << opts;
        const auto img = voxwall::render::readPng(t.path / "sub/tile_4_2.png");
        int lit = 0;
        for (size_t i = 0; i < img.rgba.size(); i += 4) lit += img.rgba[i] > 10;
        EXPECT_GT(lit, 20) << opts;  // the phantom's centre is in these tiles
    }
    EXPECT_FALSE(fs::exists(t.path / "sub/tile_0_0.png"));
}

TEST(RenderCli, MriHead) {
    if (!fs::exists(VOXWALL_MRI_HEAD))
        GTEST_SKIP() << VOXWALL_MRI_HEAD << " not installed (mricron-data)";
    CliTempDir t;
    auto r = runVoxwall("-q convert " + std::string(VOXWALL_MRI_HEAD) + " " + (t / "mri.store") +
                        " --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = runVoxwall("-q render " + (t / "mri.store") +
                   " --wall desktop --scale 0.1 --tf mri --rotate -90,0,0 --out " + (t / "out"));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto img = voxwall::render::readPng(t.path / "out/tile_0_0.png");
    // The head fills the middle of the picture; the corners are background.
    EXPECT_GT(img.at(img.width / 2, img.height / 2)[0], 60);
    EXPECT_EQ(img.at(1, 1)[0], 0);
}

TEST(RenderCli, Errors) {
    CliTempDir t;
    // Unreadable / not a store.
    expectOneLineError(runVoxwall("render " + (t / "missing") + " --out " + (t / "o")), 3,
                       "missing");
    fs::create_directories(t.path / "half/bricks");
    expectOneLineError(runVoxwall("render " + (t / "half") + " --out " + (t / "o")), 4,
                       "manifest.json");
    const std::string store = phantomStore(t);
    // Bad options.
    expectOneLineError(runVoxwall("render " + store + " --method splat"), 2, "--method");
    expectOneLineError(runVoxwall("render " + store + " --mode xray"), 2, "--mode");
    expectOneLineError(runVoxwall("render " + store + " --tf rainbow"), 2, "rainbow");
    expectOneLineError(runVoxwall("render " + store + " --scale 0"), 2, "--scale");
    expectOneLineError(
        runVoxwall("render " + store + " --wall hiperwall --tiles 11,0 --out " + (t / "o")), 2,
        "--tiles");
    // Bad transfer-function files.
    std::ofstream(t.path / "bad.json") << "{ \"Name\": \"x\", \"RGBPoints\": [0, 1, 0] }";
    expectOneLineError(runVoxwall("render " + store + " --tf " + (t / "bad.json")), 4, "bad.json");
    std::ofstream(t.path / "bad.1dt") << "3\n0 0 0 0\n1 1 1 1\n";
    expectOneLineError(runVoxwall("render " + store + " --tf " + (t / "bad.1dt")), 4, "bad.1dt");
    expectOneLineError(runVoxwall("render " + store + " --tf " + (t / "none.1dt")), 3, "none.1dt");
}

/// `voxwall ARGS` (stdout and stderr) on a machine without a GL driver: glvnd finds no EGL
/// vendor library and Mesa no DRI driver.
CliResult runWithoutGl(const std::string& args) {
    const std::string cmd =
        "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json LIBGL_DRIVERS_PATH=/nonexistent " +
        std::string(VOXWALL_EXE) + " " + args + " 2>&1";
    CliResult e;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return e;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) e.out.append(buf, n);
    const int status = ::pclose(p);
    e.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return e;
}

TEST(RenderCli, NoGlContextIsAClearError) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    // --renderer gl: every EGL platform fails; the message names them and EGL's error.
    expectOneLineError(
        runWithoutGl("render " + store + " --renderer gl --scale 0.05 --out " + (t / "o2")), 5,
        "EGL");
}

TEST(RenderCli, CpuRendererNeedsNoGlDriver) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    for (const char* renderer : {"cpu", "auto"}) {
        const auto out = t / (std::string("o-") + renderer);
        const auto r = runWithoutGl("render " + store + " --renderer " + renderer +
                                    " --wall hiperwall --scale 0.03 --tiles 4,2 5,2 --out " + out);
        ASSERT_EQ(r.exitCode, 0) << renderer << ": " << r.out;
        EXPECT_NE(r.out.find("renderer cpu"), std::string::npos) << r.out;  // the summary
        const auto j = nlohmann::json::parse(readBytes(fs::path(out) / "stats.json"));
        EXPECT_EQ(j["renderer"], "cpu") << renderer;
        const auto img = voxwall::render::readPng(fs::path(out) / "tile_4_2.png");
        int lit = 0;
        for (size_t i = 0; i < img.rgba.size(); i += 4) lit += img.rgba[i] > 10;
        EXPECT_GT(lit, 20) << renderer;  // the phantom's centre is in this tile
        EXPECT_TRUE(fs::exists(fs::path(out) / "wall.png"));
        EXPECT_TRUE(fs::exists(fs::path(out) / "levels.png"));
    }
    // A camera path (the node engine in one process) too.
    std::ofstream(t.path / "path.json")
        << R"([{"frames": 1, "interacting": true}, {"until": "refined"}])";
    const auto p =
        runWithoutGl("-q render " + store + " --renderer cpu --wall hiperwall --scale 0.02 " +
                     "--camera-path " + (t / "path.json") + " --refine-ms 0 --out " + (t / "path"));
    ASSERT_EQ(p.exitCode, 0) << p.out;
    EXPECT_EQ(nlohmann::json::parse(readBytes(t.path / "path/stats.json"))["renderer"], "cpu");
    // With a GL driver, --renderer gl (any case) draws with GL; an unknown name is a usage error.
    const auto g =
        runVoxwall("-q render " + store + " --renderer GL --scale 0.05 --out " + (t / "gl"));
    ASSERT_EQ(g.exitCode, 0) << g.out;
    EXPECT_EQ(nlohmann::json::parse(readBytes(t.path / "gl/stats.json"))["renderer"], "gl");
    expectOneLineError(runVoxwall("render " + store + " --renderer vulkan"), 2, "--renderer");
}

TEST(RenderCli, CorruptBrickAfterConvert) {
    CliTempDir t;
    const std::string store = phantomStore(t);
    fs::path brick;
    uintmax_t biggest = 0;
    for (auto& e : fs::directory_iterator(fs::path(store) / "bricks"))
        if (fs::file_size(e.path()) > biggest) biggest = fs::file_size(e.path()), brick = e.path();
    auto bytes = readBytes(brick);
    for (size_t i = bytes.size() - 40; i < bytes.size() - 20; ++i) bytes[i] ^= 0xa5;
    writeBytes(brick, bytes);
    const auto r = runVoxwall("render " + store + " --scale 0.1 --out " + (t / "o"));
    // A coarser level with a warning naming the brick, or a clear format error; never a crash.
    ASSERT_TRUE(r.exitCode == 0 || r.exitCode == 4) << r.out;
    EXPECT_NE(r.out.find(brick.stem().string()), std::string::npos) << r.out;
    if (r.exitCode == 0) {
        EXPECT_NE(r.out.find("warn"), std::string::npos) << r.out;
        EXPECT_TRUE(fs::exists(t.path / "o/wall.png"));
    }
}
