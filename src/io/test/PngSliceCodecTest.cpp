// PngSliceCodecTest.cpp — PNG folders written with libpng: 8/16-bit gray, low bit depths,
// RGB via --channel, pHYs spacing, palette and corrupt files.
#include "voxwall/io/PngSliceCodec.h"

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

TEST(PngSliceCodec, Gray16And8FoldersWithSpacing) {
    TempDir dir;
    fs::create_directories(dir / "g16");
    fs::create_directories(dir / "g8");
    std::vector<uint16_t> expected16;
    std::vector<uint8_t> expected8;
    for (int z = 0; z < 11; ++z) {
        std::vector<uint16_t> s(6 * 3), s8(6 * 3);
        for (size_t i = 0; i < s.size(); ++i) {
            s[i] = uint16_t(z * 6007 + int(i) * 257 + 1);
            s8[i] = uint16_t((z * 23 + int(i)) & 0xff);
        }
        writePng(dir / "g16" / fmt::format("s{}.png", z), 6, 3, PNG_COLOR_TYPE_GRAY, 16, s, 4000);
        writePng(dir / "g8" / fmt::format("img-{:02}.PNG", z), 6, 3, PNG_COLOR_TYPE_GRAY, 8, s8);
        expected16.insert(expected16.end(), s.begin(), s.end());
        for (auto v : s8) expected8.push_back(uint8_t(v));
    }
    auto r = openVolume(dir / "g16", {});
    EXPECT_EQ(r->info().format, "png");
    EXPECT_EQ(r->info().dims, (Vec3i{6, 3, 11}));
    EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
    EXPECT_DOUBLE_EQ(r->info().spacing[0], 0.25);
    EXPECT_DOUBLE_EQ(r->info().spacing[1], 0.125);
    EXPECT_EQ(readAllAs<uint16_t>(*r, 4), expected16);
    auto r8 = openVolume(dir / "g8", {});
    EXPECT_EQ(r8->info().sampleType, SampleType::UInt8);
    EXPECT_EQ(readAllAs<uint8_t>(*r8, 4), expected8);
    expectRegionsMatch(*r);
    expectRegionsMatch(*r8);
}

// ImageMagick and GIMP save grey images with few levels as palette PNGs (here a
// 4-bit palette of 16 non-linear grey levels, and an 8-bit one): read as 8-bit grey.
TEST(PngSliceCodec, GreyPalettesReadAsGrey) {
    TempDir dir;
    std::vector<png_color> pal16;
    for (int i = 0; i < 16; ++i) {
        const auto g = png_byte((i * i) % 251);
        pal16.push_back({g, g, g});
    }
    std::vector<uint16_t> idx(5 * 3);
    std::vector<uint8_t> expected;
    for (size_t i = 0; i < idx.size(); ++i) {
        idx[i] = uint16_t((i * 7) % 16);
        expected.push_back(uint8_t((idx[i] * idx[i]) % 251));
    }
    writePng(dir / "p4.png", 5, 3, PNG_COLOR_TYPE_PALETTE, 4, idx, 0, false, pal16);
    auto r = openVolume(dir / "p4.png", {});
    EXPECT_EQ(r->info().sampleType, SampleType::UInt8);
    EXPECT_EQ(readAllAs<uint8_t>(*r), expected);
    expectRegionsMatch(*r);  // a grey palette, one row at a time
    writePng(dir / "p8.png", 5, 3, PNG_COLOR_TYPE_PALETTE, 8, idx, 0, true, pal16);  // Adam7
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "p8.png", {})), expected);
    // An index past the palette (libpng accepts it) is an error, not a guess.
    writePng(dir / "short.png", 2, 1, PNG_COLOR_TYPE_PALETTE, 8, {0, 3}, 0, false,
             {{0, 0, 0}, {9, 9, 9}});
    expectError<FormatError>([&] { readAll(*openVolume(dir / "short.png", {})); },
                             dir / "short.png", "palette index 3 past the palette's 2 entries");
}

// pHYs follows the rule TIFF follows (Resolution.h). libpng, GIMP and ImageMagick
// write 2835 pixels/m (72 dpi) or 3780 (96 dpi) by default: display defaults, spacing unknown
// (1), not 0.35 mm; a microscope's 4000/m (0.25 mm) is physical.
TEST(PngSliceCodec, DisplayDpiIsNoSpacing) {
    TempDir dir;
    for (const uint32_t ppm : {2835u, 3780u}) {
        const fs::path p = dir / fmt::format("d{}.png", ppm);
        // writePng's y is 2 * ppm (144/192 dpi): one display default axis makes both unknown.
        writePng(p, 2, 1, PNG_COLOR_TYPE_GRAY, 8, {1, 2}, ppm);
        EXPECT_EQ(openVolume(p, {})->info().spacing, (std::array<double, 3>{1, 1, 1})) << p;
    }
    writePng(dir / "m.png", 2, 1, PNG_COLOR_TYPE_GRAY, 8, {1, 2}, 1417);  // 36 dpi and 72 dpi
    EXPECT_EQ(openVolume(dir / "m.png", {})->info().spacing, (std::array<double, 3>{1, 1, 1}));
    writePng(dir / "um.png", 2, 1, PNG_COLOR_TYPE_GRAY, 8, {1, 2}, 200000);  // 5 um, 2.5 um
    const auto sp = openVolume(dir / "um.png", {})->info().spacing;
    EXPECT_DOUBLE_EQ(sp[0], 0.005);
    EXPECT_DOUBLE_EQ(sp[1], 0.0025);
}

TEST(PngSliceCodec, LowBitDepthRgbAndGrayAlpha) {
    TempDir dir;
    std::vector<uint16_t> il(13 * 9);
    for (size_t i = 0; i < il.size(); ++i) il[i] = uint16_t(i * 509);
    writePng(dir / "adam7.png", 13, 9, PNG_COLOR_TYPE_GRAY, 16, il, 0, true);
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "adam7.png", {})), il);
    EXPECT_FALSE(openVolume(dir / "adam7.png", {})->readsRegions());  // interlaced: read whole
    writePng(dir / "g4.png", 3, 1, PNG_COLOR_TYPE_GRAY, 4, {0, 7, 15});
    // Low bit depths are expanded to 8 bits by bit replication (libpng): 7 -> 0x77, 15 -> 0xff.
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "g4.png", {})),
              (std::vector<uint8_t>{0, 0x77, 0xff}));
    writePng(dir / "rgb.png", 2, 1, PNG_COLOR_TYPE_RGB, 8, {1, 2, 3, 4, 5, 6});
    expectRgbOfTwoVoxels(dir / "rgb.png", 2);
    ReaderOptions o;
    writePng(dir / "ga.png", 2, 1, PNG_COLOR_TYPE_GRAY_ALPHA, 16, {1000, 1, 2000, 2});
    o.channels = {0};
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "ga.png", o)),
              (std::vector<uint16_t>{1000, 2000}));
    expectRegionsMatch(*openVolume(dir / "ga.png", o));
    expectRegionsMatch(*openVolume(dir / "rgb.png", {}));
    o.channels = {5};
    expectError<ValueError>([&] { openVolume(dir / "ga.png", o); }, dir / "ga.png", "`channels`");
}

TEST(PngSliceCodec, Errors) {
    TempDir dir;
    // Different sizes, different types.
    fs::create_directories(dir / "mix");
    writePng(dir / "mix" / "a1.png", 2, 2, PNG_COLOR_TYPE_GRAY, 8, {1, 2, 3, 4});
    writePng(dir / "mix" / "a2.png", 2, 2, PNG_COLOR_TYPE_GRAY, 16, {1, 2, 3, 4});
    expectError<FormatError>([&] { openVolume(dir / "mix", {}); }, dir / "mix" / "a2.png", "uint8");
    // Truncated and corrupt data: found when the slice is decoded.
    fs::create_directories(dir / "cut");
    std::vector<uint16_t> big(64 * 64);
    for (size_t i = 0; i < big.size(); ++i) big[i] = uint16_t((i * 7919) & 0xff);
    writePng(dir / "cut" / "c1.png", 64, 64, PNG_COLOR_TYPE_GRAY, 8, big);
    auto b = readBytes(dir / "cut" / "c1.png");
    writeBytes(dir / "cut" / "c2.png", b.data(), b.size() / 2);
    expectError<FormatError>(
        [&] {
            auto r = openVolume(dir / "cut", {});
            readAll(*r);
        },
        dir / "cut" / "c2.png");
    auto c = b;
    ASSERT_GT(c.size(), 70u);
    for (size_t i = 45; i < c.size() - 12; ++i)
        c[i] = std::byte(0x5a);  // the IDAT data, not its CRC
    writeBytes(dir / "bad.png", c.data(), c.size());
    expectReadError(dir / "bad.png");
    writeText(dir / "notpng.png", "hello, not a png file at all");
    ReaderOptions png;
    png.format = "png";
    expectError<FormatError>([&] { openVolume(dir / "notpng.png", png); }, dir / "notpng.png",
                             "not a PNG");
}

}  // namespace
}  // namespace voxwall::io::test
