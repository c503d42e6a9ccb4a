// ChannelReadersTest.cpp — colour and multi-channel inputs, each channel checked voxel for voxel:
// TIFF (libtiff: chunky, planar, RGBA), PNG (libpng: RGBA, palette), ImageJ hyperstacks and
// OME-TIFF (python3-tifffile), NIfTI RGB24 and 5D (nibabel), NRRD with a channel axis.
#include <png.h>

#include "TestFiles.h"
#include "voxwall/test/TiffWrite.h"

namespace voxwall::io::test {
namespace {

// The value of channel c at voxel (x, y, z) in the files below.
uint16_t f16(int c, int x, int y, int z) {
    return uint16_t(c * 1000 + z * 100 + y * 10 + x);
}
uint8_t f8(int c, int x, int y, int z) {
    return uint8_t(c * 60 + z * 16 + y * 4 + x);
}

// Every voxel of every channel of r is want(channel, x, y, z).
template <class T, class F>
void expectVoxels(VolumeReader& r, F&& want) {
    const auto v = readAllAs<T>(r, 2);
    const auto& d = r.info().dims;
    const int c = r.info().channelCount();
    ASSERT_EQ(v.size(), size_t(d.x * d.y * d.z * c));
    size_t i = 0, bad = 0;
    for (int z = 0; z < d.z; ++z)
        for (int y = 0; y < d.y; ++y)
            for (int x = 0; x < d.x; ++x)
                for (int k = 0; k < c; ++k, ++i)
                    if (v[i] != T(want(k, x, y, z)) && bad++ < 5)
                        ADD_FAILURE() << "channel " << k << " at " << x << "," << y << "," << z
                                      << ": " << int(v[i]) << ", want " << int(want(k, x, y, z));
    EXPECT_EQ(bad, 0u);
}

std::vector<std::string> names(const VolumeInfo& i) {
    std::vector<std::string> n;
    for (const auto& c : i.channels) n.push_back(c.name);
    return n;
}

bool havePython(const char* module) {
    return std::system(
               fmt::format("/usr/bin/python3 -c 'import {}' > /dev/null 2>&1", module).c_str()) ==
           0;
}

void runPython(const TempDir& dir, const std::string& script) {
    writeText(dir / "w.py", "import numpy as np\nD = '" + dir.path().string() + "'\n" + script);
    ASSERT_EQ(std::system(("/usr/bin/python3 " + (dir / "w.py").string()).c_str()), 0);
}

// A TIFF of `pages` pages of spp 8-bit samples f8(c, x, y, z); chunky or planar.
void writeTiff(const fs::path& p, int w, int h, int pages, int spp, bool planar,
               const std::string& description = "") {
    voxwall::test::TiffSpec s{w, h, pages, spp, planar, 2};
    s.description = description;
    s.describeEveryPage = true;
    voxwall::test::writeTiff8(p, s, f8);
}

TEST(ChannelReaders, TiffRgbaChunkyAndPlanarAndChannelChoice) {
    TempDir dir;
    for (bool planar : {false, true}) {
        const fs::path p = dir / (planar ? "planar.tif" : "chunky.tif");
        writeTiff(p, 5, 3, 4, 4, planar);
        auto r = openVolume(p, {});
        EXPECT_EQ(r->info().dims, (Vec3i{5, 3, 4}));
        EXPECT_EQ(r->info().interpretation, Interpretation::Rgba);
        EXPECT_EQ(names(r->info()), (std::vector<std::string>{"R", "G", "B", "A"}));
        EXPECT_EQ(r->info().channels[0].colour, (std::array<uint8_t, 3>{255, 0, 0}));
        EXPECT_EQ(r->info().sliceBytes(), 5u * 3u * 4u);
        expectVoxels<uint8_t>(*r, f8);
        ReaderOptions o;
        o.channels = {2, 0};  // in the order given
        auto two = openVolume(p, o);
        EXPECT_EQ(two->info().interpretation, Interpretation::Multichannel);
        EXPECT_EQ(names(two->info()), (std::vector<std::string>{"B", "R"}));
        expectVoxels<uint8_t>(
            *two, [](int c, int x, int y, int z) { return f8(c == 0 ? 2 : 0, x, y, z); });
        o.channels = {0, 1, 2};
        EXPECT_EQ(openVolume(p, o)->info().interpretation, Interpretation::Rgb);
        o.channels = {1};
        auto one = openVolume(p, o);
        EXPECT_EQ(one->info().channelCount(), 1);
        EXPECT_EQ(one->info().interpretation, Interpretation::Grey);
        expectVoxels<uint8_t>(*one, [](int, int x, int y, int z) { return f8(1, x, y, z); });
        o.channels = {4};
        expectError<ValueError>([&] { openVolume(p, o); }, p, "`channels` 4 out of range");
        o.channels = {1, 1};
        expectError<ValueError>([&] { openVolume(p, o); }, p, "twice");
    }
    // A folder of single-page RGB slices: the channels pass through the slice stack.
    fs::create_directories(dir / "slices");
    for (int z = 0; z < 3; ++z) {
        voxwall::test::writeTiff8(dir / "slices" / fmt::format("s{}.tif", z), {4, 2, 1, 3},
                                  [z](int c, int x, int y, int) { return f8(c, x, y, z); });
    }
    auto s = openVolume(dir / "slices", {});
    EXPECT_EQ(s->info().interpretation, Interpretation::Rgb);
    expectVoxels<uint8_t>(*s, f8);
}

// PNG RGBA, a colour palette with transparency, and 16-bit RGB.
TEST(ChannelReaders, PngRgbaPaletteAnd16BitRgb) {
    TempDir dir;
    // Palette entry i is (i*40, 255-i*30, i*7), alpha 255-i*20 (a tRNS chunk).
    std::vector<png_color> palette(6);
    std::vector<png_byte> alpha(6);
    for (int i = 0; i < 6; ++i) {
        palette[size_t(i)] = {png_byte(i * 40), png_byte(255 - i * 30), png_byte(i * 7)};
        alpha[size_t(i)] = png_byte(255 - i * 20);
    }
    auto write = [&](const fs::path& p, int colorType, int depth, int z) {
        const int w = 3, h = 2;
        const int ch = colorType == PNG_COLOR_TYPE_RGBA  ? 4
                       : colorType == PNG_COLOR_TYPE_RGB ? 3
                                                         : 1;
        std::vector<uint16_t> samples(size_t(w * h * ch));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < ch; ++c)
                    samples[size_t((y * w + x) * ch + c)] =
                        colorType == PNG_COLOR_TYPE_PALETTE ? uint16_t((x + y * w + z) % 6)
                        : depth == 8                        ? uint16_t(f8(c, x, y, z))
                                                            : uint16_t(f16(c, x, y, z));
        writePng(p, w, h, colorType, depth, samples, 0, false, palette, alpha);
    };
    for (auto [name, type, depth] :
         {std::tuple{"rgba", PNG_COLOR_TYPE_RGBA, 8}, std::tuple{"pal", PNG_COLOR_TYPE_PALETTE, 8},
          std::tuple{"rgb16", PNG_COLOR_TYPE_RGB, 16}}) {
        fs::create_directories(dir / name);
        for (int z = 0; z < 3; ++z) write(dir / name / fmt::format("s{}.png", z), type, depth, z);
    }
    auto rgba = openVolume(dir / "rgba", {});
    EXPECT_EQ(rgba->info().interpretation, Interpretation::Rgba);
    expectVoxels<uint8_t>(*rgba, f8);
    auto pal = openVolume(dir / "pal", {});
    EXPECT_EQ(pal->info().interpretation, Interpretation::Rgba);  // tRNS: alpha
    expectVoxels<uint8_t>(*pal, [](int c, int x, int y, int z) {
        const int i = (x + y * 3 + z) % 6;
        return c == 0 ? i * 40 : c == 1 ? 255 - i * 30 : c == 2 ? i * 7 : 255 - i * 20;
    });
    auto rgb16 = openVolume(dir / "rgb16", {});
    EXPECT_EQ(rgb16->info().interpretation, Interpretation::Multichannel);
    EXPECT_EQ(rgb16->info().sampleType, SampleType::UInt16);
    EXPECT_EQ(names(rgb16->info()), (std::vector<std::string>{"R", "G", "B"}));
    expectVoxels<uint16_t>(*rgb16, f16);
}

// ImageJ's channel LUTs (tifffile writes them in the IJMetadata tag) colour the channels: each
// LUT's brightest entry; without LUTs the default colours stay (the test below).
TEST(ChannelReaders, ImageJHyperstackLutColours) {
    if (!havePython("tifffile")) GTEST_SKIP() << "python3-tifffile not installed";
    TempDir dir;
    runPython(dir, R"(
import tifffile
a = np.zeros((2, 3, 4, 5), np.uint8)
luts = []
for top in [(255, 0, 0), (0, 128, 255), (255, 255, 0)]:
    lut = np.zeros((3, 256), np.uint8)
    for k in range(3):
        lut[k] = np.linspace(0, top[k], 256).astype(np.uint8)
    luts.append(lut)
tifffile.imwrite(D + '/lut.tif', a, imagej=True, metadata={'axes': 'ZCYX', 'LUTs': luts})
)");
    auto r = openVolume(dir / "lut.tif", {});
    ASSERT_EQ(r->info().channelCount(), 3);
    EXPECT_EQ(r->info().channels[0].colour, (std::array<uint8_t, 3>{255, 0, 0}));
    EXPECT_EQ(r->info().channels[1].colour, (std::array<uint8_t, 3>{0, 128, 255}));
    EXPECT_EQ(r->info().channels[2].colour, (std::array<uint8_t, 3>{255, 255, 0}));
}

TEST(ChannelReaders, ImageJHyperstackByTifffile) {
    if (!havePython("tifffile")) GTEST_SKIP() << "python3-tifffile not installed";
    TempDir dir;
    // ZCYX, 2 channels of 3 slices: pages c fastest, then z.
    runPython(dir, R"(
import tifffile
a = np.zeros((3, 2, 4, 5), np.uint16)
for z in range(3):
    for c in range(2):
        for y in range(4):
            for x in range(5):
                a[z, c, y, x] = c * 1000 + z * 100 + y * 10 + x
tifffile.imwrite(D + '/hs.tif', a, imagej=True, metadata={'axes': 'ZCYX'})
b = np.zeros((2, 3, 2, 4, 5), np.uint16)  # TZCYX: two time points
for t in range(2):
    b[t] = a + 7 * t
tifffile.imwrite(D + '/hst.tif', b, imagej=True, metadata={'axes': 'TZCYX'})
)");
    const fs::path hs = dir / "hs.tif";
    auto r = openVolume(hs, {});
    EXPECT_EQ(r->info().dims, (Vec3i{5, 4, 3}));  // the channels are not stacked along z
    EXPECT_EQ(r->info().channelCount(), 2);
    EXPECT_EQ(r->info().interpretation, Interpretation::Multichannel);
    EXPECT_EQ(names(r->info()), (std::vector<std::string>{"ch0", "ch1"}));
    EXPECT_EQ(r->info().channels[0].colour, (std::array<uint8_t, 3>{0, 255, 0}));
    EXPECT_EQ(r->info().channels[1].colour, (std::array<uint8_t, 3>{255, 0, 255}));
    expectVoxels<uint16_t>(*r, f16);
    ReaderOptions o;
    o.channels = {1};
    auto one = openVolume(hs, o);
    EXPECT_EQ(one->info().dims, (Vec3i{5, 4, 3}));
    EXPECT_EQ(one->info().channelCount(), 1);
    expectVoxels<uint16_t>(*one, [](int, int x, int y, int z) { return f16(1, x, y, z); });
    // Time: refused without --time, then each time point.
    const fs::path hst = dir / "hst.tif";
    expectError<FormatError>([&] { openVolume(hst, {}); }, hst, "`time`");
    ReaderOptions t;
    t.time = 1;
    expectVoxels<uint16_t>(*openVolume(hst, t),
                           [](int c, int x, int y, int z) { return f16(c, x, y, z) + 7; });
    t.time = 2;
    expectError<ValueError>([&] { openVolume(hst, t); }, hst, "`time` 2 out of range");
}

TEST(ChannelReaders, InconsistentHyperstacksAreRefused) {
    TempDir dir;
    struct Bad {
        const char* name;
        int pages, spp;
        std::string description, mention;
    };
    for (const Bad& b : {
             // Says 2 channels x 4 slices = 8 images, has 6 pages.
             Bad{"bad.tif", 6, 1, "ImageJ=1.53t\nimages=8\nchannels=2\nslices=4\n",
                 "channels=2 slices=4"},
             // Channels in pages and samples at once.
             Bad{"rgb.tif", 2, 3, "ImageJ=1.53t\nimages=2\nchannels=2\n", "3 samples per pixel"},
             // OME-XML that does not match the pages.
             Bad{"bad.ome.tif", 5, 1,
                 "<?xml version=\"1.0\"?><OME><Image><Pixels DimensionOrder=\"XYCZT\" "
                 "SizeX=\"4\" SizeY=\"3\" SizeC=\"2\" SizeZ=\"3\" SizeT=\"1\" "
                 "Type=\"uint8\"/></Image></OME>",
                 "SizeC=2 SizeZ=3"},
             Bad{"broken.ome.tif", 1, 1,
                 "<?xml version=\"1.0\"?><OME><Image><Pixels SizeX=", "not valid XML"},
         }) {
        const fs::path p = dir / b.name;
        writeTiff(p, 4, 3, b.pages, b.spp, false, b.description);
        expectError<FormatError>([&] { openVolume(p, {}); }, p, b.mention);
    }
    // A consistent one of libtiff's, in XYCZT order: page = c + 2 z.
    const fs::path good = dir / "good.ome.tif";
    writeTiff(good, 4, 3, 6, 1, false,
              "<?xml version=\"1.0\"?><OME><Image><Pixels DimensionOrder=\"XYCZT\" SizeX=\"4\" "
              "SizeY=\"3\" SizeC=\"2\" SizeZ=\"3\" SizeT=\"1\" Type=\"uint8\" "
              "PhysicalSizeX=\"2\" PhysicalSizeXUnit=\"nm\"><Channel Name=\"a\" "
              "Color=\"-16776961\"/><Channel Name=\"b\"/></Pixels></Image></OME>");
    auto g = openVolume(good, {});
    EXPECT_EQ(g->info().dims, (Vec3i{4, 3, 3}));
    EXPECT_EQ(names(g->info()), (std::vector<std::string>{"a", "b"}));
    EXPECT_EQ(g->info().channels[0].colour, (std::array<uint8_t, 3>{255, 0, 0}));  // 0xFF0000FF
    EXPECT_NEAR(g->info().spacing[0], 2e-6, 1e-12);
    EXPECT_NEAR(g->info().spacing[1], 1.0, 1e-12);  // not given: 1
    expectVoxels<uint8_t>(*g, [](int c, int x, int y, int z) { return f8(0, x, y, c + 2 * z); });
}

TEST(ChannelReaders, OmeTiffByTifffile) {
    if (!havePython("tifffile")) GTEST_SKIP() << "python3-tifffile not installed";
    TempDir dir;
    runPython(dir, R"(
import tifffile
b = np.zeros((2, 3, 4, 3, 5), np.uint16)  # TCZYX
for t in range(2):
    for c in range(3):
        for z in range(4):
            for y in range(3):
                for x in range(5):
                    b[t, c, z, y, x] = c * 1000 + z * 100 + y * 10 + x + 5 * t
tifffile.imwrite(D + '/c.ome.tif', b, ome=True, metadata={'axes': 'TCZYX',
    'PhysicalSizeX': 0.5, 'PhysicalSizeY': 0.25, 'PhysicalSizeZ': 2.0,
    'Channel': {'Name': ['DAPI', 'GFP', 'RFP']}})
)");
    const fs::path p = dir / "c.ome.tif";
    expectError<FormatError>([&] { openVolume(p, {}); }, p,
                             "2 time points, choose one with `time`");
    ReaderOptions o;
    o.time = 1;
    auto r = openVolume(p, o);
    EXPECT_EQ(r->info().format, "ome-tiff");
    EXPECT_EQ(r->info().dims, (Vec3i{5, 3, 4}));
    EXPECT_EQ(names(r->info()), (std::vector<std::string>{"DAPI", "GFP", "RFP"}));
    EXPECT_EQ(r->info().interpretation, Interpretation::Multichannel);
    EXPECT_NEAR(r->info().spacing[0], 0.0005, 1e-12);  // micrometres, in mm
    EXPECT_NEAR(r->info().spacing[1], 0.00025, 1e-12);
    EXPECT_NEAR(r->info().spacing[2], 0.002, 1e-12);
    expectVoxels<uint16_t>(*r, [](int c, int x, int y, int z) { return f16(c, x, y, z) + 5; });
    o.time = 0;
    o.channels = {2};
    auto one = openVolume(p, o);
    EXPECT_EQ(names(one->info()), (std::vector<std::string>{"RFP"}));
    expectVoxels<uint16_t>(*one, [](int, int x, int y, int z) { return f16(2, x, y, z); });
}

TEST(ChannelReaders, NiftiRgb24And5DByNibabel) {
    if (!havePython("nibabel")) GTEST_SKIP() << "python3-nibabel not installed";
    TempDir dir;
    runPython(dir, R"(
import nibabel as nib
X, Y, Z = 4, 3, 2
rgb = np.zeros((X, Y, Z), dtype=[('R', 'u1'), ('G', 'u1'), ('B', 'u1')])
v = np.zeros((X, Y, Z, 1, 3), np.uint16)
for x in range(X):
    for y in range(Y):
        for z in range(Z):
            rgb[x, y, z] = tuple(c * 60 + z * 16 + y * 4 + x for c in range(3))
            for c in range(3):
                v[x, y, z, 0, c] = c * 1000 + z * 100 + y * 10 + x
nib.save(nib.Nifti1Image(rgb, np.eye(4)), D + '/rgb.nii')
img = nib.Nifti1Image(v, np.eye(4))
img.header.set_intent('vector')
nib.save(img, D + '/v.nii.gz')
)");
    auto rgb = openVolume(dir / "rgb.nii", {});
    EXPECT_EQ(rgb->info().interpretation, Interpretation::Rgb);
    EXPECT_EQ(rgb->info().dims, (Vec3i{4, 3, 2}));
    expectVoxels<uint8_t>(*rgb, f8);
    auto v = openVolume(dir / "v.nii.gz", {});  // gzipped: a stream per channel
    EXPECT_EQ(v->info().channelCount(), 3);
    EXPECT_EQ(v->info().interpretation, Interpretation::Multichannel);
    expectVoxels<uint16_t>(*v, f16);
    ReaderOptions o;
    o.channels = {2, 1};
    expectVoxels<uint16_t>(*openVolume(dir / "v.nii.gz", o),
                           [](int c, int x, int y, int z) { return f16(2 - c, x, y, z); });
}

TEST(ChannelReaders, NrrdChannelAxisAndBounds) {
    TempDir dir;
    auto nrrd = [&](const fs::path& p, int channels) {
        std::string s = fmt::format(
            "NRRD0004\ntype: ushort\ndimension: 4\nsizes: {} 3 2 2\nkinds: vector domain domain "
            "domain\nendian: little\nencoding: raw\n\n",
            channels);
        std::vector<uint16_t> d;
        for (int z = 0; z < 2; ++z)
            for (int y = 0; y < 2; ++y)
                for (int x = 0; x < 3; ++x)
                    for (int c = 0; c < channels; ++c) d.push_back(f16(c, x, y, z));
        s.append(reinterpret_cast<const char*>(d.data()), d.size() * 2);
        writeText(p, s);
    };
    nrrd(dir / "v3.nrrd", 3);
    auto r = openVolume(dir / "v3.nrrd", {});
    EXPECT_EQ(r->info().dims, (Vec3i{3, 2, 2}));
    EXPECT_EQ(r->info().interpretation, Interpretation::Multichannel);
    EXPECT_EQ(r->info().channels[2].colour, (std::array<uint8_t, 3>{0, 255, 255}));
    expectVoxels<uint16_t>(*r, f16);
    // 17 channels: more than a store holds, unless chosen.
    nrrd(dir / "v17.nrrd", 17);
    expectError<FormatError>([&] { openVolume(dir / "v17.nrrd", {}); }, dir / "v17.nrrd",
                             "at most 16");
    ReaderOptions o;
    o.channels = {16, 3};
    expectVoxels<uint16_t>(*openVolume(dir / "v17.nrrd", o), [](int c, int x, int y, int z) {
        return f16(c == 0 ? 16 : 3, x, y, z);
    });
    // --time is for time series only: never silently ignored.
    ReaderOptions t;
    t.time = 0;
    expectError<ValueError>([&] { openVolume(dir / "v3.nrrd", t); }, dir / "v3.nrrd", "`volume`");
}

TEST(ChannelReaders, InterpretationNamesAndDefaults) {
    for (auto i : {Interpretation::Grey, Interpretation::Rgb, Interpretation::Rgba,
                   Interpretation::Multichannel})
        EXPECT_EQ(parseInterpretation(toString(i)), i);
    EXPECT_EQ(parseInterpretation("RGB"), std::nullopt);
    const auto m = defaultChannels(7, Interpretation::Multichannel);
    EXPECT_EQ(m[0].colour, (std::array<uint8_t, 3>{0, 255, 0}));    // green
    EXPECT_EQ(m[1].colour, (std::array<uint8_t, 3>{255, 0, 255}));  // magenta
    EXPECT_EQ(m[5].colour, (std::array<uint8_t, 3>{0, 0, 255}));    // blue
    EXPECT_EQ(m[6].colour, m[0].colour);
    EXPECT_EQ(m[6].name, "ch6");
    EXPECT_EQ(defaultChannels(4, Interpretation::Rgba)[3].name, "A");
}

}  // namespace
}  // namespace voxwall::io::test
