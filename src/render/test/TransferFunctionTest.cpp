// TransferFunctionTest.cpp — presets, window/level, ParaView JSON and .1dt files, bad files.
#include "voxwall/render/TransferFunction.h"

#include <gtest/gtest.h>

#include <fstream>

#include "voxwall/core/Error.h"
#include "voxwall/test/TempDir.h"

namespace voxwall::render::test {
namespace {

using voxwall::test::TempDir;

void write(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
}

TEST(TransferFunction, PresetsAndUnknownNames) {
    for (const auto& name : TransferFunction::presetNames()) {
        const auto tf = TransferFunction::preset(name);
        EXPECT_EQ(tf.lut().size(), size_t(TransferFunction::kLutSize));
        EXPECT_EQ(tf.sample(0.0)[3], 0.0f) << name;  // the background is transparent
        EXPECT_GT(tf.maxAlpha(0, 1), 0.0f) << name;
    }
    EXPECT_THROW(TransferFunction::preset("rainbow"), ValueError);
    EXPECT_THROW(TransferFunction::resolve("rainbow"), ValueError);
    EXPECT_THROW(TransferFunction::resolve("/nonexistent/tf.json"), IoError);
}

TEST(TransferFunction, WindowLevel) {
    auto tf = TransferFunction::preset("gray");
    EXPECT_FALSE(tf.window());
    tf.setWindowLevel(100, 80);
    EXPECT_DOUBLE_EQ((*tf.window())[0], 30);
    EXPECT_DOUBLE_EQ((*tf.window())[1], 130);
    EXPECT_THROW(tf.setWindow(5, 5), ValueError);
}

TEST(TransferFunction, ParaViewJsonRoundTripsAndSetsTheWindow) {
    TempDir dir;
    const auto tf = TransferFunction::preset("ct-bone");
    const auto path = dir.path / "bone.json";
    write(path, tf.toParaView(10, 1000).dump());
    const auto back = TransferFunction::resolve(path.string());
    ASSERT_TRUE(back.window());
    EXPECT_DOUBLE_EQ((*back.window())[0], 10);
    EXPECT_DOUBLE_EQ((*back.window())[1], 1000);
    for (double u : {0.0, 0.3, 0.5, 0.62, 0.9, 1.0})
        for (int c = 0; c < 4; ++c)
            EXPECT_NEAR(back.sample(u)[size_t(c)], tf.sample(u)[size_t(c)], 0.01) << u;
    // A normalized map (x in [0, 1], no opacity points): rescaled to the window, alpha a ramp.
    write(dir.path / "cool.json", R"([{"Name": "cool", "RGBPoints": [0, 0, 0, 1, 1, 1, 0, 0]}])");
    const auto cool = TransferFunction::loadParaView(dir.path / "cool.json");
    EXPECT_FALSE(cool.window());
    EXPECT_NEAR(cool.sample(0.5)[0], 0.5, 1e-3);
    EXPECT_NEAR(cool.sample(0.5)[3], 0.5, 1e-3);
    EXPECT_EQ(cool.name(), "cool");
}

TEST(TransferFunction, ImageVis1dt) {
    TempDir dir;
    write(dir.path / "ramp.1dt", "3\n0 0 0 0\n0.5 0.5 0.5 0.25\n1 1 1 1\n");
    const auto tf = TransferFunction::resolve((dir.path / "ramp.1dt").string());
    ASSERT_TRUE(tf.window());
    EXPECT_DOUBLE_EQ((*tf.window())[1], 2);
    EXPECT_NEAR(tf.sample(0.5)[3], 0.25, 1e-3);
}

TEST(TransferFunction, BadFilesAreFormatErrorsNamingTheFile) {
    TempDir dir;
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"a.json", "{ not json"},
        {"b.json", R"({"Name": "x"})"},
        {"c.json", R"({"RGBPoints": [0, 1, 0]})"},
        {"d.json", R"({"RGBPoints": [0, 1, 0, "red"]})"},
        {"e.1dt", "3\n0 0 0 0\n1 1 1 1\n"},
        {"f.1dt", "2\n0 0 0 0\n1 1 1 2\n"},
        {"g.1dt", "two\n"},
        {"h.1dt", "2\n0 0 0 0\n1 1 1 1\n0 0 0 0\n"},
        {"i.1dt", ""},
        {"j.json", R"({"Name": {}, "RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1]})"},
        {"k.json", R"({"RGBPoints": {"x": 1}})"},
        {"l.json", R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 1]})"},
        {"m.json", std::string(100000, '[') + std::string(100000, ']')},
        {"n.json", "[]"},
        {"o.json", R"({"RGBPoints": [0, 1, 1, 1000, 1, 0, 0, 0]})"},  // colour past 1
        {"p.json", R"({"RGBPoints": [0, -0.5, 0, 0, 1, 0, 0, 0]})"},
    };
    for (const auto& [name, text] : bad) {
        write(dir.path / name, text);
        try {
            TransferFunction::resolve((dir.path / name).string());
            ADD_FAILURE() << name << " was accepted";
        } catch (const FormatError& e) {
            EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
        }
    }
}

TEST(TransferFunction, ParaViewKnotsAreSortedByXAsParaViewDoes) {
    TempDir dir;
    // The same map with its knots in two orders: the same table.
    write(dir.path / "sorted.json", R"({"RGBPoints": [0, 0, 0, 0, 0.5, 1, 0, 0, 1, 1, 1, 1],
        "Points": [0, 0, 0.5, 0, 1, 1, 0.5, 0]})");
    write(dir.path / "shuffled.json", R"({"RGBPoints": [1, 1, 1, 1, 0, 0, 0, 0, 0.5, 1, 0, 0],
        "Points": [1, 1, 0.5, 0, 0, 0, 0.5, 0]})");
    const auto a = TransferFunction::loadParaView(dir.path / "sorted.json");
    const auto b = TransferFunction::loadParaView(dir.path / "shuffled.json");
    EXPECT_EQ(a.lut(), b.lut());
    EXPECT_NEAR(a.sample(0.25)[0], 0.5, 1e-3);
    EXPECT_NEAR(a.sample(0.75)[1], 0.5, 1e-3);
    EXPECT_NEAR(a.sample(0.25)[3], 0.25, 1e-3);
}

TEST(TransferFunction, AParaViewMapOf100kKnotsIsExactAtEach) {
    // 100000 knots x = i (stored values), red = i mod 2 (a saw), green = i / 99999 (a ramp):
    // read in O(N log N) (quadratic before: 16 s); the table follows the ramp in green.
    TempDir dir;
    const int n = 100000;
    {
        std::ofstream f(dir.path / "saw.json");
        f << "{\"RGBPoints\": [";
        for (int i = 0; i < n; ++i)
            f << (i ? "," : "") << i << "," << (i % 2) << "," << i / 99999.0 << ",0";
        f << "]}";
    }
    const auto tf = TransferFunction::loadParaView(dir.path / "saw.json");
    ASSERT_TRUE(tf.window());
    EXPECT_DOUBLE_EQ((*tf.window())[1], n - 1);
    for (const double u : {0.0, 0.1, 0.5, 0.9, 1.0}) EXPECT_NEAR(tf.sample(u)[1], u, 1e-3) << u;
    // Alpha is ParaView's default ramp over x without "Points".
    EXPECT_NEAR(tf.sample(0.5)[3], 0.5, 1e-3);
}

}  // namespace
}  // namespace voxwall::render::test
