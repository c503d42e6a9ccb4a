// NrrdReaderTest.cpp — NRRD files written by teem's `unu` (teem-apps) and by hand per the spec.
#include "voxwall/io/NrrdReader.h"

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

std::vector<uint16_t> ramp(size_t n) {
    std::vector<uint16_t> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = uint16_t(i * 311 + 7);
    return v;
}

std::vector<uint16_t> swapped(std::vector<uint16_t> v) {
    for (auto& x : v) x = uint16_t((x << 8) | (x >> 8));
    return v;
}

int run(const std::string& cmd) {
    return std::system(("(" + cmd + ") > /dev/null 2>&1").c_str());
}

TEST(NrrdReader, WrittenByUnu) {
    if (!haveCommand("teem-unu")) GTEST_SKIP() << "teem-apps not installed";
    TempDir dir;
    const auto data = ramp(5 * 4 * 3);
    writeVector(dir / "le.raw", data);
    writeVector(dir / "be.raw", swapped(data));
    const std::string d = dir.path().string();
    // Attached, gzip, big-endian input declared as such; spacings.
    ASSERT_EQ(
        run(fmt::format("teem-unu make -i {0}/be.raw -t ushort -s 5 4 3 -en big -sp 0.5 0.75 2 "
                        "-e gzip -o {0}/gz.nrrd",
                        d)),
        0);
    // Attached raw, written big-endian by unu itself.
    ASSERT_EQ(
        run(fmt::format(
            "teem-unu make -i {0}/le.raw -t ushort -s 5 4 3 -en little -sp 1 1 3 "
            "-o {0}/tmp.nrrd && teem-unu save -f nrrd -en big -i {0}/tmp.nrrd -o {0}/big.nrrd",
            d)),
        0);
    // Detached header + gzip data, and a header-only .nhdr pointing at our raw file.
    ASSERT_EQ(run(fmt::format("teem-unu save -f nrrd -e gzip -i {0}/gz.nrrd -o {0}/det.nhdr", d)),
              0);
    ASSERT_EQ(run(fmt::format("teem-unu make -h -i {0}/le.raw -t ushort -s 5 4 3 -en little "
                              "-spc RAS -dirs '(0.2,0,0) (0,0.3,0) (0,0,0.4)' -o {0}/ho.nhdr",
                              d)),
              0);
    struct Case {
        const char* name;
        std::array<double, 3> spacing;
    };
    for (const Case& c : {Case{"gz.nrrd", {0.5, 0.75, 2}}, Case{"big.nrrd", {1, 1, 3}},
                          Case{"det.nhdr", {0.5, 0.75, 2}}, Case{"ho.nhdr", {0.2, 0.3, 0.4}}}) {
        auto r = openVolume(dir / c.name, {});
        EXPECT_EQ(r->info().format, "nrrd");
        EXPECT_EQ(r->info().dims, (Vec3i{5, 4, 3})) << c.name;
        EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
        for (int i = 0; i < 3; ++i)
            EXPECT_NEAR(r->info().spacing[size_t(i)], c.spacing[size_t(i)], 1e-9) << c.name;
        EXPECT_EQ(readAllAs<uint16_t>(*r, 2), data) << c.name;
    }
    // A signed short volume: windowed.
    std::vector<int16_t> s = {-1000, -500, 0, 500, 1000, 3000};
    writeVector(dir / "s.raw", s);
    ASSERT_EQ(run(fmt::format(
                  "teem-unu make -i {0}/s.raw -t short -s 3 2 1 -en little -o {0}/s.nrrd", d)),
              0);
    ReaderOptions o;
    o.window = std::array<double, 2>{-1000, 1000};
    auto r = openVolume(dir / "s.nrrd", o);
    EXPECT_EQ(r->info().mapping.originalType, "int16");
    EXPECT_EQ(readAllAs<uint16_t>(*r),
              (std::vector<uint16_t>{0, 16384, 32768, 49151, 65535, 65535}));
}

TEST(NrrdReader, HandWrittenAttachedAndDetached) {
    TempDir dir;
    const auto data = ramp(3 * 2 * 2);
    std::string hdr =
        "NRRD0004\n# a comment\ntype: unsigned short\ndimension: 3\nsizes: 3 2 2\nendian: big\n"
        "encoding: raw\nspace: left-posterior-superior\n"
        "space directions: (0,0.5,0) (0.25,0,0) (0,0,4)\nmodality:=CT\n\n";
    auto be = swapped(data);
    std::string file = hdr + std::string(reinterpret_cast<const char*>(be.data()), be.size() * 2);
    writeText(dir / "a.nrrd", file);
    auto r = openVolume(dir / "a.nrrd", {});
    EXPECT_EQ(r->info().spacing, (std::array<double, 3>{0.5, 0.25, 4}));
    EXPECT_EQ(readAllAs<uint16_t>(*r), data);
    // Detached, with a byte skip, relative data file name.
    writeText(dir / "d.nhdr",
              "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 3 2 2\nendian: little\n"
              "encoding: raw\nbyte skip: 5\nspacings: 1 2 3\ndata file: d.bin\n");
    std::string bin =
        "HEAD!" + std::string(reinterpret_cast<const char*>(data.data()), data.size() * 2);
    writeText(dir / "d.bin", bin);
    auto rd = openVolume(dir / "d.nhdr", {});
    EXPECT_EQ(rd->info().spacing, (std::array<double, 3>{1, 2, 3}));
    EXPECT_EQ(readAllAs<uint16_t>(*rd), data);
    expectRegionsMatch(*r);  // big-endian: swapped
    expectRegionsMatch(*rd);
}

TEST(NrrdReader, ChannelsAndVolumes) {
    TempDir dir;
    std::string rgb =
        "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 3 2 1\nkinds: RGB-color domain domain\n"
        "encoding: raw\n\n";
    rgb += std::string("\x01\x02\x03\x04\x05\x06", 6);
    writeText(dir / "rgb.nrrd", rgb);
    expectRgbOfTwoVoxels(dir / "rgb.nrrd", 2);
    for (const std::vector<int>& keep : {std::vector<int>{}, {2, 0}}) {
        ReaderOptions o;
        o.channels = keep;
        auto r = openVolume(dir / "rgb.nrrd", o);
        expectRegionsMatch(*r);
    }
    std::string t = "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 2 1 1 3\nencoding: raw\n\n";
    t += std::string("\x01\x02\x03\x04\x05\x06", 6);
    writeText(dir / "t.nrrd", t);
    expectError<FormatError>([&] { openVolume(dir / "t.nrrd", {}); }, dir / "t.nrrd", "`volume`");
    ReaderOptions v;
    v.volume = 1;
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "t.nrrd", v)), (std::vector<uint8_t>{3, 4}));
}

TEST(NrrdReader, Errors) {
    TempDir dir;
    const std::string base = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\n";
    writeText(dir / "short.nrrd", base + "encoding: raw\n\n" + std::string(60, 'x'));
    expectError<FormatError>([&] { openVolume(dir / "short.nrrd", {}); }, dir / "short.nrrd",
                             "truncated");
    writeText(dir / "bz.nrrd", base + "encoding: bzip2\n\n" + std::string(64, 'x'));
    expectError<FormatError>([&] { openVolume(dir / "bz.nrrd", {}); }, dir / "bz.nrrd", "bzip2");
    writeText(dir / "nt.nrrd", "NRRD0004\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n");
    expectError<FormatError>([&] { openVolume(dir / "nt.nrrd", {}); }, dir / "nt.nrrd", "type");
    writeText(dir / "ll.nrrd",
              "NRRD0004\ntype: int64\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: "
              "raw\n\n12345678");
    expectError<FormatError>([&] { openVolume(dir / "ll.nrrd", {}); }, dir / "ll.nrrd", "int64");
    writeText(dir / "m.nhdr", base + "encoding: raw\ndata file: missing.raw\n");
    expectError<IoError>([&] { openVolume(dir / "m.nhdr", {}); }, dir / "missing.raw");
    writeText(dir / "gz.nrrd", base + "encoding: gzip\n\n" + std::string(64, 'x'));
    expectError<FormatError>([&] { openVolume(dir / "gz.nrrd", {}); }, dir / "gz.nrrd", "gzip");
    writeText(dir / "sz.nrrd",
              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4\nencoding: raw\n\n");
    expectError<FormatError>([&] { openVolume(dir / "sz.nrrd", {}); }, dir / "sz.nrrd", "sizes");
}

}  // namespace
}  // namespace voxwall::io::test
