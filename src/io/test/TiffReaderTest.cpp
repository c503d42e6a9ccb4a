// TiffReaderTest.cpp — TIFFs written with libtiff's own API: strips, tiles, BigTIFF, LZW,
// Deflate, multi-page and folders, RGB, errors.
#include "voxwall/io/TiffReader.h"

#include <tiffio.h>

#include "TestFiles.h"
#include "voxwall/test/TiffPatch.h"

namespace voxwall::io::test {
namespace {

struct TiffSpec {
    uint32_t width = 7, height = 5;
    uint16_t bps = 8, spp = 1, sampleFormat = SAMPLEFORMAT_UINT;
    uint16_t compression = COMPRESSION_NONE;
    bool tiled = false, bigTiff = false, separate = false, bigEndian = false;
    uint16_t predictor = 1;
    uint32_t tile = 16, rowsPerStrip = 2;
    std::string description;
    float xres = 0, yres = 0;
    uint16_t resUnit = RESUNIT_NONE;
};

// Writes pages of width*height*spp samples (interleaved) of bps/8 bytes each.
void writeTiff(const fs::path& p, const TiffSpec& s,
               const std::vector<std::vector<uint8_t>>& pages) {
    TIFF* t =
        TIFFOpen(p.c_str(), s.bigTiff ? (s.bigEndian ? "w8b" : "w8") : (s.bigEndian ? "wb" : "w"));
    ASSERT_TRUE(t);
    const size_t bytes = s.bps / 8;
    for (const auto& page : pages) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, s.width);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, s.height);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, s.bps);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, s.spp);
        TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, s.sampleFormat);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, s.spp == 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_PLANARCONFIG,
                     s.separate ? PLANARCONFIG_SEPARATE : PLANARCONFIG_CONTIG);
        TIFFSetField(t, TIFFTAG_COMPRESSION, s.compression);
        if (s.predictor != 1) TIFFSetField(t, TIFFTAG_PREDICTOR, s.predictor);
        if (pages.size() > 1) {
            TIFFSetField(t, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
            TIFFSetField(t, TIFFTAG_PAGENUMBER, uint16_t(&page - pages.data()),
                         uint16_t(pages.size()));
        }
        if (!s.description.empty())
            TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, s.description.c_str());
        if (s.xres > 0) {
            TIFFSetField(t, TIFFTAG_XRESOLUTION, s.xres);
            TIFFSetField(t, TIFFTAG_YRESOLUTION, s.yres);
            TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, s.resUnit);
        }
        const size_t planes = s.separate ? s.spp : 1, spp = s.separate ? 1 : s.spp;
        auto sample = [&](size_t plane, size_t x, size_t y, size_t b) {
            const size_t ch = s.separate ? plane : 0;
            // interleaved source index
            return page[((y * s.width + x) * s.spp + ch) * bytes + b];
        };
        if (s.tiled) {
            TIFFSetField(t, TIFFTAG_TILEWIDTH, s.tile);
            TIFFSetField(t, TIFFTAG_TILELENGTH, s.tile);
            std::vector<uint8_t> tile(size_t(TIFFTileSize(t)));
            for (size_t pl = 0; pl < planes; ++pl)
                for (uint32_t y0 = 0; y0 < s.height; y0 += s.tile)
                    for (uint32_t x0 = 0; x0 < s.width; x0 += s.tile) {
                        std::fill(tile.begin(), tile.end(), 0);
                        for (uint32_t y = y0; y < std::min(s.height, y0 + s.tile); ++y)
                            for (uint32_t x = x0; x < std::min(s.width, x0 + s.tile); ++x)
                                for (size_t c = 0; c < spp; ++c)
                                    for (size_t b = 0; b < bytes; ++b)
                                        tile[(((y - y0) * s.tile + (x - x0)) * spp + c) * bytes +
                                             b] =
                                            s.separate
                                                ? sample(pl, x, y, b)
                                                : page[((y * s.width + x) * spp + c) * bytes + b];
                        ASSERT_GE(TIFFWriteTile(t, tile.data(), x0, y0, 0, uint16_t(pl)), 0);
                    }
        } else {
            TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, s.rowsPerStrip);
            std::vector<uint8_t> row(s.width * spp * bytes);
            for (size_t pl = 0; pl < planes; ++pl)
                for (uint32_t y = 0; y < s.height; ++y) {
                    for (uint32_t x = 0; x < s.width; ++x)
                        for (size_t c = 0; c < spp; ++c)
                            for (size_t b = 0; b < bytes; ++b)
                                row[(x * spp + c) * bytes + b] =
                                    s.separate ? sample(pl, x, y, b)
                                               : page[((y * s.width + x) * spp + c) * bytes + b];
                    ASSERT_EQ(TIFFWriteScanline(t, row.data(), y, uint16_t(pl)), 1);
                }
        }
        ASSERT_TRUE(TIFFWriteDirectory(t));
    }
    TIFFClose(t);
}

template <class T>
std::vector<uint8_t> asBytes(const std::vector<T>& v) {
    std::vector<uint8_t> b(v.size() * sizeof(T));
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

std::vector<uint16_t> page16(const TiffSpec& s, int z) {
    std::vector<uint16_t> v(size_t(s.width) * s.height);
    for (size_t i = 0; i < v.size(); ++i) v[i] = uint16_t(i * 523 + size_t(z) * 10007 + 3);
    return v;
}

TEST(TiffReader, MultiPageStripsTilesBigTiffAndCompressions) {
    TempDir dir;
    struct Case {
        const char* name;
        TiffSpec spec;
    };
    std::vector<Case> cases;
    TiffSpec base;
    base.width = 37, base.height = 21, base.bps = 16;
    cases.push_back({"strips.tif", base});
    TiffSpec lzw = base;
    lzw.compression = COMPRESSION_LZW;
    cases.push_back({"lzw.tif", lzw});
    TiffSpec deflate = base;
    deflate.compression = COMPRESSION_ADOBE_DEFLATE;
    deflate.rowsPerStrip = 5;
    cases.push_back({"deflate.tif", deflate});
    TiffSpec tiles = base;
    tiles.tiled = true;
    tiles.compression = COMPRESSION_LZW;
    cases.push_back({"tiles.tif", tiles});
    TiffSpec big = base;
    big.bigTiff = true;
    big.tiled = true;
    big.compression = COMPRESSION_ADOBE_DEFLATE;
    cases.push_back({"big.tif", big});
    TiffSpec predictor = base;  // horizontal differencing, as microscopes often write
    predictor.compression = COMPRESSION_LZW;
    predictor.predictor = PREDICTOR_HORIZONTAL;
    cases.push_back({"predictor.tif", predictor});
    TiffSpec motorola = deflate;  // big-endian ("MM") file
    motorola.bigEndian = true;
    cases.push_back({"motorola.tif", motorola});
    TiffSpec motorolaRaw = base;  // big-endian and uncompressed: rows read where they lie
    motorolaRaw.bigEndian = true;
    cases.push_back({"motorola-raw.tif", motorolaRaw});
    TiffSpec packbits = base;
    packbits.compression = COMPRESSION_PACKBITS;
    cases.push_back({"packbits.tiff", packbits});
    for (const auto& c : cases) {
        std::vector<std::vector<uint8_t>> pages;
        std::vector<uint16_t> expected;
        for (int z = 0; z < 4; ++z) {
            const auto p = page16(c.spec, z);
            pages.push_back(asBytes(p));
            expected.insert(expected.end(), p.begin(), p.end());
        }
        writeTiff(dir / c.name, c.spec, pages);
        auto r = openVolume(dir / c.name, {});
        EXPECT_EQ(r->info().format, "tiff");
        EXPECT_EQ(r->info().dims, (Vec3i{37, 21, 4})) << c.name;
        EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
        EXPECT_EQ(readAllAs<uint16_t>(*r, 3), expected) << c.name;
        SCOPED_TRACE(c.name);
        expectRegionsMatch(*r);
    }
}

TEST(TiffReader, Folder8BitNaturalOrderAndSpacing) {
    TempDir dir;
    TiffSpec s;
    s.width = 9, s.height = 4;
    s.description = "ImageJ=1.53t\nimages=12\nslices=12\nunit=micron\nspacing=2.5\n";
    s.xres = 2.0f, s.yres = 4.0f;  // pixels per micron
    std::vector<uint8_t> expected;
    for (int z = 0; z < 12; ++z) {
        std::vector<uint8_t> p(36);
        for (size_t i = 0; i < p.size(); ++i) p[i] = uint8_t(z * 20 + int(i));
        expected.insert(expected.end(), p.begin(), p.end());
        writeTiff(dir / fmt::format("slice{}.tif", z + 1), s,
                  {p});  // slice1..slice12: natural order
    }
    writeText(dir / "notes.txt", "not a slice");
    auto r = openVolume(dir.path(), {});
    EXPECT_EQ(r->info().dims, (Vec3i{9, 4, 12}));
    EXPECT_EQ(r->info().spacing, (std::array<double, 3>{0.5, 0.25, 2.5}));
    EXPECT_EQ(readAllAs<uint8_t>(*r, 5), expected);
    expectRegionsMatch(*r);
}

// X/YResolution by the rule PNG's pHYs follows (Resolution.h): 72 and 96 dpi
// (what ImageMagick, GIMP and scanners' drivers write by default) are display resolutions, spacing
// unknown (1); other inch and centimetre resolutions are physical; no unit is aspect only.
TEST(TiffReader, ResolutionRuleSharedWithPng) {
    TempDir dir;
    struct Case {
        float xres, yres;
        uint16_t unit;
        std::array<double, 3> spacing;
    };
    const Case cases[] = {
        {72, 72, RESUNIT_INCH, {1, 1, 1}},
        {96, 96, RESUNIT_INCH, {1, 1, 1}},
        {28.35f, 28.35f, RESUNIT_CENTIMETER, {1, 1, 1}},  // 72 dpi written per centimetre
        {254, 127, RESUNIT_INCH, {0.1, 0.2, 1}},          // a 254 dpi film scan: 0.1 mm
        {40, 20, RESUNIT_CENTIMETER, {0.25, 0.5, 1}},
        {300, 300, RESUNIT_NONE, {1, 1, 1}},
    };
    for (const Case& c : cases) {
        TiffSpec s;
        s.width = 2, s.height = 1;
        s.xres = c.xres, s.yres = c.yres, s.resUnit = c.unit;
        const fs::path p = dir / fmt::format("r{}-{}.tif", c.xres, c.unit);
        writeTiff(p, s, {{1, 2}});
        const auto sp = openVolume(p, {})->info().spacing;
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(sp[size_t(a)], c.spacing[size_t(a)], 1e-6) << p;
    }
}

TEST(TiffReader, RgbAllChannelsOrOneContigAndSeparate) {
    TempDir dir;
    for (bool separate : {false, true}) {
        TiffSpec s;
        s.width = 3, s.height = 2, s.spp = 3, s.separate = separate, s.tiled = separate;
        std::vector<uint8_t> rgb(18);
        for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = uint8_t(i);
        const fs::path p = dir / (separate ? "sep.tif" : "rgb.tif");
        writeTiff(p, s, {rgb});
        auto all = openVolume(p, {});
        EXPECT_EQ(all->info().interpretation, Interpretation::Rgb);
        EXPECT_EQ(readAllAs<uint8_t>(*all), rgb) << p;
        expectRegionsMatch(*all);
        ReaderOptions o;
        o.channels = {2, 0};
        expectRegionsMatch(*openVolume(p, o));
        o.channels = {1};
        EXPECT_EQ(readAllAs<uint8_t>(*openVolume(p, o)),
                  (std::vector<uint8_t>{1, 4, 7, 10, 13, 16}))
            << p;
    }
}

TEST(TiffReader, SignedAndFloatAreWindowed) {
    TempDir dir;
    TiffSpec s;
    s.width = 4, s.height = 1, s.bps = 16, s.sampleFormat = SAMPLEFORMAT_INT;
    writeTiff(dir / "i16.tif", s, {asBytes(std::vector<int16_t>{-1000, 0, 1000, 2000})});
    ReaderOptions o;
    o.window = std::array<double, 2>{-1000, 1000};
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "i16.tif", o)),
              (std::vector<uint16_t>{0, 32768, 65535, 65535}));
    s.bps = 32, s.sampleFormat = SAMPLEFORMAT_IEEEFP;
    writeTiff(dir / "f.tif", s, {asBytes(std::vector<float>{0.f, 0.25f, 0.5f, 1.f})});
    o.window = std::array<double, 2>{0, 1};
    o.type = SampleType::UInt8;
    auto r = openVolume(dir / "f.tif", o);
    EXPECT_EQ(r->info().mapping.originalType, "float32");
    EXPECT_EQ(readAllAs<uint8_t>(*r), (std::vector<uint8_t>{0, 64, 128, 255}));
}

TEST(TiffReader, Errors) {
    TempDir dir;
    TiffSpec s;
    s.width = 8, s.height = 8, s.compression = COMPRESSION_ADOBE_DEFLATE, s.rowsPerStrip = 8;
    std::vector<uint8_t> p(64, 9);
    for (size_t i = 0; i < p.size(); ++i) p[i] = uint8_t(i * 7);
    // Slices of different size in a folder.
    fs::create_directories(dir / "sizes");
    writeTiff(dir / "sizes" / "a1.tif", s, {p});
    TiffSpec s2 = s;
    s2.width = 4, s2.height = 16;
    writeTiff(dir / "sizes" / "a2.tif", s2, {p});
    expectError<FormatError>([&] { openVolume(dir / "sizes", {}); }, dir / "sizes" / "a2.tif",
                             "8x8");
    // Slices of different type.
    fs::create_directories(dir / "types");
    writeTiff(dir / "types" / "a1.tif", s, {p});
    TiffSpec s16 = s;
    s16.bps = 16, s16.width = 4;
    writeTiff(dir / "types" / "a2.tif", s16, {p});
    expectError<FormatError>([&] { openVolume(dir / "types", {}); }, dir / "types" / "a2.tif",
                             "uint16");
    // Missing slice in a numbered sequence.
    fs::create_directories(dir / "gap");
    for (int i : {1, 2, 4}) writeTiff(dir / "gap" / fmt::format("img_{:03}.tif", i), s, {p});
    expectError<FormatError>([&] { openVolume(dir / "gap", {}); }, dir / "gap" / "img_003.tif",
                             "missing slice");
    // Empty folder.
    fs::create_directories(dir / "empty");
    expectError<FormatError>([&] { openVolume(dir / "empty", {}); }, dir / "empty", "empty");
    ReaderOptions tiff;
    tiff.format = "tiff";
    expectError<FormatError>([&] { openVolume(dir / "empty", tiff); }, dir / "empty", "empty");
    // Truncated: the compressed strip is cut.
    writeTiff(dir / "ok.tif", s, {p});
    auto b = readBytes(dir / "ok.tif");
    // Data comes after the 8-byte header, the directory after the data: cut inside the data by
    // zeroing it (a cut file loses its directory, tested below).
    auto corrupt = b;
    for (size_t i = 8; i < 30; ++i) corrupt[i] = std::byte(0xff);
    writeBytes(dir / "corrupt.tif", corrupt.data(), corrupt.size());
    expectReadError(dir / "corrupt.tif");
    writeBytes(dir / "cut.tif", b.data(), b.size() / 2);
    expectReadError(dir / "cut.tif");
    writeBytes(dir / "hdr.tif", b.data(), 6);
    expectError<FormatError>([&] { openVolume(dir / "hdr.tif", {}); }, dir / "hdr.tif");
    // Unsupported compression: a codec libtiff lacks (Pixar log with no zlib? use an unknown id).
    auto unk = b;
    voxwall::test::setTiffShortTag(unk.data(), 259, 60000);  // Compression: an unknown scheme
    writeBytes(dir / "unk.tif", unk.data(), unk.size());
    expectError<FormatError>([&] { openVolume(dir / "unk.tif", {}); }, dir / "unk.tif",
                             "compression");
    // Pages of different size in one file.
    TIFF* t = TIFFOpen((dir / "mixed.tif").c_str(), "w");
    for (uint32_t w : {8u, 6u}) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, 1u);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 8);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFWriteScanline(t, p.data(), 0, 0);
        TIFFWriteDirectory(t);
    }
    TIFFClose(t);
    expectError<FormatError>([&] { openVolume(dir / "mixed.tif", {}); }, dir / "mixed.tif",
                             "page 1");
}

}  // namespace
}  // namespace voxwall::io::test
