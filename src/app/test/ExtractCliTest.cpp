// `voxwall extract` over many brick layers: the output, written one layer while the next is
// decoded, is the same bytes however the volume is cut into layers, and an error in a later
// layer leaves no output behind.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string_view>

#include "CliTestUtil.h"

using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

// 40x24x70 uint8, depth 3 and 2 levels: bricks of 8x4x12, so six brick layers in z (the last
// one partial) and no empty brick inside the volume.
constexpr int kX = 40, kY = 24, kZ = 70;

std::vector<unsigned char> layeredVolume() {
    std::vector<unsigned char> b;
    for (int z = 0; z < kZ; ++z)
        for (int y = 0; y < kY; ++y)
            for (int x = 0; x < kX; ++x)
                b.push_back((unsigned char)(1 + (x * 7 + y * 3 + z * 11) % 250));
    return b;
}

std::string makeStore(const CliTempDir& t) {
    writeBytes(t / "v.raw", layeredVolume());
    const auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / "s") +
                              " --dims 40,24,70 --type uint8 --depth 3 --levels 2 --no-progress");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return t / "s";
}

// Appends, rather than `"literal" + std::string`, which GCC 12 warns about (-Wrestrict, a false
// positive).
std::string cat(std::initializer_list<std::string_view> parts) {
    std::string s;
    for (auto p : parts) s += p;
    return s;
}

}  // namespace

TEST(ExtractCli, ManyLayersRoundTripIsByteEqual) {
    CliTempDir t;
    const auto store = makeStore(t);
    EXPECT_EQ(extractBytes(t, store, "l0.raw", "--level 0"), layeredVolume());
    const auto nii = extractBytes(t, store, "l0.nii", "--level 0");
    ASSERT_EQ(nii.size(), 352u + size_t(kX) * kY * kZ);
    EXPECT_TRUE(std::equal(nii.begin() + 352, nii.end(), layeredVolume().begin()));
}

TEST(ExtractCli, LevelIsTheSameWhateverTheLayerCount) {
    CliTempDir t;
    const auto store = makeStore(t);
    // Each level, whole, against z pieces extracted separately and concatenated: the pieces cut
    // the six brick layers elsewhere (at multiples of 4 = 2^2, so every level's slabs abut), and
    // the first piece is one partial layer, the others span several.
    const int cuts[] = {0, 8, 20, 44, kZ};
    for (int level = 0; level <= 2; ++level) {
        const std::string l = std::to_string(level), lv = cat({"--level ", l});
        const auto whole = extractBytes(t, store, cat({"w", l, ".raw"}), lv);
        std::vector<unsigned char> pieces;
        for (int i = 0; i + 1 < int(std::size(cuts)); ++i) {
            const std::string box =
                cat({"0,0,", std::to_string(cuts[i]), ",", std::to_string(kX), ",",
                     std::to_string(kY), ",", std::to_string(cuts[i + 1])});
            const auto p = extractBytes(t, store, cat({"p", l, "_", std::to_string(i), ".raw"}),
                                        cat({lv, " --box ", box}));
            pieces.insert(pieces.end(), p.begin(), p.end());
        }
        EXPECT_EQ(whole.size(),
                  size_t(((kX >> level)) * (kY >> level) * ((kZ + (1 << level) - 1) >> level)))
            << "level " << level;
        EXPECT_EQ(whole, pieces) << "level " << level;
        const auto nii = extractBytes(t, store, cat({"w", l, ".nii"}), lv);
        ASSERT_EQ(nii.size(), 352u + whole.size()) << "level " << level;
        EXPECT_TRUE(std::equal(nii.begin() + 352, nii.end(), whole.begin())) << "level " << level;
    }
}

TEST(ExtractCli, CorruptBrickInALaterLayerLeavesNoOutput) {
    CliTempDir t;
    const auto store = makeStore(t);
    // Brick (0,0,5), in the last layer: octant digits root first, bit 2 = z, so z = 5 -> "404".
    // Layers 0-4 decode and are written before it is reached.
    const fs::path brick = fs::path(store) / "bricks/404.vxb";
    ASSERT_TRUE(fs::exists(brick));
    auto bytes = readBytes(brick);
    for (size_t i = 40; i < 60 && i < bytes.size(); ++i) bytes[i] ^= 0x5a;
    writeBytes(brick, bytes);
    for (const char* out : {"o.raw", "o.nii"}) {
        expectOneLineError(runVoxwall("extract " + store + " " + (t / out) + " --level 0"), 4,
                           "404.vxb");
        EXPECT_FALSE(fs::exists(t.path / out)) << out;
        EXPECT_FALSE(fs::exists(t.path / (std::string(out) + ".partial"))) << out;
    }
    // Level 2 reads only a prefix of the brick, which may or may not cross the damage; either
    // way there is a complete file or none.
    const auto r = runVoxwall("extract " + store + " " + (t / "l2.raw") + " --level 2");
    if (r.exitCode == 0)
        EXPECT_EQ(fs::file_size(t.path / "l2.raw"), size_t(10 * 6 * 18));
    else
        EXPECT_FALSE(fs::exists(t.path / "l2.raw"));
    EXPECT_FALSE(fs::exists(t.path / "l2.raw.partial"));
}
