// SliceStackReaderTest.cpp — natural order, numbered sequences, and raw slice folders.
#include "voxwall/io/SliceStackReader.h"

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

TEST(SliceStackReader, NaturalOrder) {
    std::vector<std::string> names = {"slice10.raw",  "slice2.raw", "slice1.raw",
                                      "slice02b.raw", "a",          "slice100.raw"};
    std::sort(names.begin(), names.end(), naturalLess);
    EXPECT_EQ(names, (std::vector<std::string>{"a", "slice1.raw", "slice2.raw", "slice02b.raw",
                                               "slice10.raw", "slice100.raw"}));
    EXPECT_TRUE(naturalLess("img_009", "img_010"));
    EXPECT_FALSE(naturalLess("x10", "x9"));
    EXPECT_TRUE(naturalLess("x", "x1"));
}

TEST(SliceStackReader, RawSlicesInNaturalOrder) {
    TempDir dir;
    std::vector<uint16_t> expected;
    for (int z = 0; z < 12; ++z) {
        std::vector<uint16_t> s(5 * 2);
        for (size_t i = 0; i < s.size(); ++i) s[i] = uint16_t(z * 100 + int(i));
        // Big-endian files, named without zero padding: slice2 must come before slice10.
        std::vector<uint16_t> be = s;
        for (auto& v : be) v = uint16_t((v << 8) | (v >> 8));
        writeVector(dir / fmt::format("slice{}.raw", z), be);
        expected.insert(expected.end(), s.begin(), s.end());
    }
    writeText(dir / "README.txt", "raw slices");
    ReaderOptions o;
    o.dims = Vec3i{5, 2, 0};  // z unset: the number of files
    o.type = SampleType::UInt16;
    o.bigEndian = true;
    auto r = openVolume(dir.path(), o);
    EXPECT_EQ(r->info().format, "raw-slices");
    EXPECT_EQ(r->info().dims, (Vec3i{5, 2, 12}));
    EXPECT_EQ(readAllAs<uint16_t>(*r, 5), expected);
    expectRegionsMatch(*r);
    o.dims = Vec3i{5, 2, 12};
    EXPECT_EQ(openVolume(dir.path(), o)->info().dims.z, 12);
    o.dims = Vec3i{5, 2, 11};
    expectError<FormatError>([&] { openVolume(dir.path(), o); }, dir.path(), "11 slices");
    o.dims = Vec3i{4, 2, 0};
    expectError<FormatError>([&] { openVolume(dir.path(), o); }, dir / "slice0.raw", "`dims`");
}

TEST(SliceStackReader, Errors) {
    TempDir dir;
    ReaderOptions o;
    o.dims = Vec3i{2, 2, 0};
    expectError<FormatError>([&] { openVolume(dir.path(), o); }, dir.path(), "empty");
    for (int z : {0, 1, 2, 5}) writeText(dir / fmt::format("s{:04}.raw", z), "abcd");
    expectError<FormatError>([&] { openVolume(dir.path(), o); }, dir / "s0003.raw",
                             "missing slice");
    fs::remove(dir / "s0005.raw");
    writeText(dir / "s0003.raw", "abc");  // one byte short
    expectError<FormatError>([&] { openVolume(dir.path(), o); }, dir / "s0003.raw", "size 3");
    writeText(dir / "s0003.raw", "abcd");
    auto r = openVolume(dir.path(), o);
    EXPECT_EQ(r->info().dims, (Vec3i{2, 2, 4}));
    // A slice that changes after opening is still caught while reading.
    writeText(dir / "s0003.raw", "ab");
    std::vector<std::byte> buf(16);
    expectError<FormatError>([&] { r->readSlices(0, 4, buf); }, dir / "s0003.raw");
    expectError<IoError>([&] { openVolume(dir / "nothere", o); }, dir / "nothere", "no such");
}

}  // namespace
}  // namespace voxwall::io::test
