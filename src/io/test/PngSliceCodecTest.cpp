// PngSliceCodecTest.cpp — PNG folders written with libpng: 8/16-bit gray, low bit depths,
// RGB via --channel, pHYs spacing, palette and corrupt files.
#include "voxwall/io/PngSliceCodec.h"

#include <png.h>

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

// Writes a PNG of the given colour type and depth; samples as 16-bit values, packed by libpng.
void writePng(const fs::path& p, uint32_t w, uint32_t h, int colorType, int depth,
              const std::vector<uint16_t>& samples, uint32_t ppm = 0, bool interlaced = false) {
    FILE* fp = std::fopen(p.c_str(), "wb");
    ASSERT_TRUE(fp);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    ASSERT_EQ(setjmp(png_jmpbuf(png)), 0);
    png_init_io(png, fp);
    png_set_IHDR(png, info, w, h, depth, colorType,
                 interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (colorType == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[2] = {{0, 0, 0}, {255, 255, 255}};
        png_set_PLTE(png, info, pal, 2);
    }
    if (ppm) png_set_pHYs(png, info, ppm, ppm * 2, PNG_RESOLUTION_METER);
    png_write_info(png, info);
    const int ch = colorType == PNG_COLOR_TYPE_RGB          ? 3
                   : colorType == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                                                            : 1;
    const size_t rowBytes = png_get_rowbytes(png, info);
    std::vector<uint8_t> image(rowBytes * h, 0);
    std::vector<png_bytep> rows(h);
    for (uint32_t y = 0; y < h; ++y) {
        uint8_t* row = image.data() + y * rowBytes;
        rows[y] = row;
        for (uint32_t i = 0; i < w * uint32_t(ch); ++i) {
            const uint16_t v = samples[y * w * uint32_t(ch) + i];
            if (depth == 16) {
                row[2 * i] = uint8_t(v >> 8);
                row[2 * i + 1] = uint8_t(v);
            } else if (depth == 8) {
                row[i] = uint8_t(v);
            } else {  // packed, most significant bits first
                const uint32_t bit = i * uint32_t(depth);
                row[bit / 8] |= uint8_t(v << (8 - depth - bit % 8));
            }
        }
    }
    png_write_image(png, rows.data());  // all Adam7 passes when interlaced
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
}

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
}

TEST(PngSliceCodec, LowBitDepthRgbAndGrayAlpha) {
    TempDir dir;
    std::vector<uint16_t> il(13 * 9);
    for (size_t i = 0; i < il.size(); ++i) il[i] = uint16_t(i * 509);
    writePng(dir / "adam7.png", 13, 9, PNG_COLOR_TYPE_GRAY, 16, il, 0, true);
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "adam7.png", {})), il);
    writePng(dir / "g4.png", 3, 1, PNG_COLOR_TYPE_GRAY, 4, {0, 7, 15});
    // Low bit depths are expanded to 8 bits by bit replication (libpng): 7 -> 0x77, 15 -> 0xff.
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "g4.png", {})),
              (std::vector<uint8_t>{0, 0x77, 0xff}));
    writePng(dir / "rgb.png", 2, 1, PNG_COLOR_TYPE_RGB, 8, {1, 2, 3, 4, 5, 6});
    auto all = openVolume(dir / "rgb.png", {});
    EXPECT_EQ(all->info().interpretation, Interpretation::Rgb);
    EXPECT_EQ(readAllAs<uint8_t>(*all), (std::vector<uint8_t>{1, 2, 3, 4, 5, 6}));
    ReaderOptions o;
    o.channels = {2};
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "rgb.png", o)), (std::vector<uint8_t>{3, 6}));
    writePng(dir / "ga.png", 2, 1, PNG_COLOR_TYPE_GRAY_ALPHA, 16, {1000, 1, 2000, 2});
    o.channels = {0};
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "ga.png", o)),
              (std::vector<uint16_t>{1000, 2000}));
    o.channels = {5};
    expectError<ValueError>([&] { openVolume(dir / "ga.png", o); }, dir / "ga.png", "--channel");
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
    expectError<FormatError>(
        [&] {
            auto r = openVolume(dir / "bad.png", {});
            readAll(*r);
        },
        dir / "bad.png");
    writeText(dir / "notpng.png", "hello, not a png file at all");
    ReaderOptions png;
    png.format = "png";
    expectError<FormatError>([&] { openVolume(dir / "notpng.png", png); }, dir / "notpng.png",
                             "not a PNG");
}

}  // namespace
}  // namespace voxwall::io::test
