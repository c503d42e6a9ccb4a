// ZarrReaderTest.cpp — Zarr v2 arrays and OME-Zarr 0.4 groups written by Debian's python3-zarr,
// Zarr v3 arrays and an NGFF 0.5 group written by the v3 spec (zarr_fixtures.py), compared voxel
// for voxel with numpy's values; then hostile folders.
#include "voxwall/io/ZarrReader.h"

#include <blosc.h>
#include <zlib.h>

#include "MutationSeeds.h"
#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

class ZarrReaderTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        sDir = new TempDir();
        const std::string cmd = fmt::format("/usr/bin/python3 {}/src/io/test/zarr_fixtures.py {}",
                                            VOXWALL_SOURCE_DIR, sDir->path().string());
        sWritten = std::system(cmd.c_str()) == 0;
    }
    static void TearDownTestSuite() {
        delete sDir;
        sDir = nullptr;
    }
    void SetUp() override {
        ASSERT_TRUE(sWritten) << "zarr_fixtures.py failed (python3-zarr, python3-numcodecs)";
    }
    static fs::path fixture(const std::string& name) { return sDir->path() / name; }
    // A copy of a fixture that a test may damage.
    fs::path copyOf(const std::string& name) {
        const fs::path to = mScratch / name;
        fs::copy(fixture(name), to, fs::copy_options::recursive);
        return to;
    }

    static TempDir* sDir;
    static bool sWritten;
    TempDir mScratch;
};
TempDir* ZarrReaderTest::sDir = nullptr;
bool ZarrReaderTest::sWritten = false;

TEST_F(ZarrReaderTest, EveryCodecDtypeAndOrderMatchesNumpy) {
    struct Case {
        const char* name;
        ScalarType type;
    };
    std::vector<Case> cases;
    static std::vector<std::string> bloscNames = [] {
        std::vector<std::string> v;
        for (const char* cname : {"lz4", "lz4hc", "blosclz", "zstd", "zlib"})
            for (const char* shuffle : {"noshuffle", "shuffle", "bitshuffle"})
                v.push_back(fmt::format("blosc-{}-{}.zarr", cname, shuffle));
        return v;
    }();
    for (const auto& n : bloscNames) cases.push_back({n.c_str(), ScalarType::UInt16});
    for (const char* n : {"zlib.zarr", "gzip.zarr", "zstd.zarr", "raw.zarr", "forder.zarr",
                          "slash.zarr", "be-u2.zarr", "be-u2-blosc.zarr", "v3-zstd.zarr"})
        cases.push_back({n, ScalarType::UInt16});
    cases.push_back({"u1.zarr", ScalarType::UInt8});
    cases.push_back({"f4.zarr", ScalarType::Float32});
    cases.push_back({"be-f4.zarr", ScalarType::Float32});
    cases.push_back({"v3-transpose.zarr", ScalarType::Float32});
    cases.push_back({"f8.zarr", ScalarType::Float64});
    cases.push_back({"i2.zarr", ScalarType::Int16});
    cases.push_back({"i1.zarr", ScalarType::Int8});
    cases.push_back({"u4.zarr", ScalarType::UInt32});
    cases.push_back({"i4.zarr", ScalarType::Int32});
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        const auto want = readBytes(fixture(std::string(c.name) + ".expected"));
        // Slabs of 1 and 2 slices cut the 3-slice chunks (the row cache), 3 and 7 do not.
        for (const int64_t slab : {1, 2, 3, 7}) {
            ZarrReader r(fixture(c.name), {});
            EXPECT_EQ(r.info().dims, (Vec3i{13, 10, 7}));
            EXPECT_EQ(r.info().type, c.type);
            EXPECT_EQ(r.info().format, "zarr");
            EXPECT_EQ(r.info().channelCount(), 1);
            EXPECT_EQ(readAll(r, slab), want) << "slab " << slab;
        }
        ZarrReader r(fixture(c.name), {});
        expectRegionsMatch(r);
    }
}

TEST_F(ZarrReaderTest, Uint16ThroughOpenVolumeAndWindowedInt16) {
    auto r = openVolume(fixture("blosc-lz4-shuffle.zarr"), {});
    EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
    EXPECT_TRUE(r->info().mapping.originalType.empty());
    EXPECT_EQ(readAll(*r), readBytes(fixture("blosc-lz4-shuffle.zarr.expected")));
    // --format zarr, given the .zarray file itself.
    ReaderOptions o;
    o.format = "zarr";
    EXPECT_EQ(readAll(*openVolume(fixture("raw.zarr") / ".zarray", o)),
              readBytes(fixture("raw.zarr.expected")));
    // int16 is windowed as other readers' int16: the window's ends map to 0 and 65535.
    ReaderOptions w;
    w.window = std::array<double, 2>{-20000.0, 20000.0};
    auto i2 = openVolume(fixture("i2.zarr"), w);
    EXPECT_EQ(i2->info().mapping.originalType, "int16");
    const auto raw = readBytes(fixture("i2.zarr.expected"));
    const auto got = readAllAs<uint16_t>(*i2);
    ASSERT_EQ(got.size() * 2, raw.size());
    for (size_t i = 0; i < got.size(); ++i) {
        int16_t v;
        std::memcpy(&v, raw.data() + 2 * i, 2);
        const double t = std::clamp((double(v) + 20000.0) / 40000.0, 0.0, 1.0);
        ASSERT_EQ(got[i], std::lround(t * 65535)) << i;
    }
}

TEST_F(ZarrReaderTest, TwoDimensionalArrayIsOneSlice) {
    ZarrReader r(fixture("yx.zarr"), {});
    EXPECT_EQ(r.info().dims, (Vec3i{13, 10, 1}));
    EXPECT_EQ(readAll(r, 1), readBytes(fixture("yx.zarr.expected")));
}

TEST_F(ZarrReaderTest, MissingChunksReadAsTheFillValue) {
    // python-zarr wrote 2 of the 27 chunks (the others are all 42, its fill value).
    for (const int64_t slab : {1, 7}) {
        ZarrReader r(fixture("sparse.zarr"), {});
        EXPECT_EQ(readAll(r, slab), readBytes(fixture("sparse.zarr.expected")));
    }
    // v3: chunk c/1/1/2 is absent, its fill value is 9.
    EXPECT_FALSE(fs::exists(fixture("v3-zstd.zarr") / "c" / "1" / "1" / "2"));
}

TEST_F(ZarrReaderTest, OmeZarrMultiscaleChannelsLevelsAndMicrometres) {
    auto r = openVolume(fixture("ome.zarr"), {});
    EXPECT_EQ(r->info().format, "ome-zarr");
    EXPECT_EQ(r->info().dims, (Vec3i{13, 10, 7}));
    ASSERT_EQ(r->info().channelCount(), 2);
    EXPECT_EQ(r->info().channels[0], (ChannelInfo{"DAPI", {0, 0, 255}}));
    EXPECT_EQ(r->info().channels[1], (ChannelInfo{"GFP", {0, 255, 0}}));
    EXPECT_EQ(r->info().interpretation, Interpretation::Multichannel);
    // scale x 0.25 (dataset) * 2 (multiscale), y 0.5, z 2.0 micrometres, in mm.
    EXPECT_DOUBLE_EQ(r->info().spacing[0], 0.0005);
    EXPECT_DOUBLE_EQ(r->info().spacing[1], 0.0005);
    EXPECT_DOUBLE_EQ(r->info().spacing[2], 0.002);
    EXPECT_EQ(readAll(*r, 2), readBytes(fixture("ome.zarr.expected")));
    expectRegionsMatch(*r);

    ReaderOptions one;
    one.channels = {1};
    auto c1 = openVolume(fixture("ome.zarr"), one);
    ASSERT_EQ(c1->info().channelCount(), 1);
    EXPECT_EQ(c1->info().channels[0].name, "GFP");
    EXPECT_EQ(readAll(*c1, 3), readBytes(fixture("ome.zarr-c1.expected")));
    expectRegionsMatch(*c1);

    ReaderOptions level;
    level.scaleLevel = 1;
    auto l1 = openVolume(fixture("ome.zarr"), level);
    EXPECT_EQ(l1->info().dims, (Vec3i{7, 5, 4}));
    EXPECT_DOUBLE_EQ(l1->info().spacing[0], 0.001);
    EXPECT_DOUBLE_EQ(l1->info().spacing[1], 0.001);
    EXPECT_DOUBLE_EQ(l1->info().spacing[2], 0.004);
    EXPECT_EQ(readAll(*l1, 3), readBytes(fixture("ome.zarr-level1.expected")));

    level.scaleLevel = 2;
    expectError<ValueError>([&] { openVolume(fixture("ome.zarr"), level); }, fixture("ome.zarr"),
                            "`scaleLevel` 2 out of range: the multiscale has 2 level(s)");
    one.channels = {2};
    expectError<ValueError>([&] { openVolume(fixture("ome.zarr"), one); }, fixture("ome.zarr"),
                            "`channels`");
}

TEST_F(ZarrReaderTest, TimeAxisNeedsTimeOption) {
    expectError<FormatError>([&] { openVolume(fixture("time.zarr"), {}); }, fixture("time.zarr"),
                             "3 time points: choose one with `time` T (0..2)");
    ReaderOptions o;
    o.time = 2;
    auto r = openVolume(fixture("time.zarr"), o);
    EXPECT_EQ(r->info().dims, (Vec3i{13, 10, 7}));
    EXPECT_EQ(r->info().channelCount(), 1);
    EXPECT_DOUBLE_EQ(r->info().spacing[0], 0.0001);  // 100 nm
    EXPECT_DOUBLE_EQ(r->info().spacing[2], 0.0003);
    EXPECT_EQ(readAll(*r, 2), readBytes(fixture("time.zarr-t2.expected")));
    o.time = 3;
    expectError<ValueError>([&] { openVolume(fixture("time.zarr"), o); }, fixture("time.zarr"),
                            "`time` 3 out of range");
}

TEST_F(ZarrReaderTest, ZarrV3NgffGroup) {
    auto r = openVolume(fixture("v3-ome.zarr"), {});
    EXPECT_EQ(r->info().format, "ome-zarr");
    EXPECT_EQ(r->info().spacing, (std::array<double, 3>{0.5, 0.75, 1.5}));
    EXPECT_EQ(readAll(*r, 2), readBytes(fixture("v3-ome.zarr.expected")));
}

// Only the chunks that intersect the slab asked for are read: the last z-row's chunks are
// damaged, the slices before them still read.
TEST_F(ZarrReaderTest, ReadsOnlyTheChunksOfTheSlab) {
    const fs::path dir = copyOf("raw.zarr");
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x) writeText(dir / fmt::format("2.{}.{}", y, x), "short");
    ZarrReader r(dir, {});
    std::vector<std::byte> slab(r.info().sliceBytes() * 6);
    r.readSlices(0, 6, slab);
    const auto want = readBytes(fixture("raw.zarr.expected"));
    EXPECT_TRUE(std::equal(slab.begin(), slab.end(), want.begin()));
    expectError<FormatError>(
        [&] { r.readSlices(6, 1, std::span(slab).first(r.info().sliceBytes())); }, dir / "2.0.0",
        "chunk file of 5 bytes; a chunk of [3,4,5] uint16 is 120 bytes");
}

std::vector<std::byte> zlibOf(size_t n) {
    std::vector<Bytef> in(n, 7);
    uLongf size = compressBound(uLong(n));
    std::vector<std::byte> out(size);
    compress(reinterpret_cast<Bytef*>(out.data()), &size, in.data(), uLong(n));
    out.resize(size);
    return out;
}

std::vector<std::byte> bloscOf(size_t n) {
    std::vector<uint16_t> in(n / 2, 7);
    std::vector<std::byte> out(n + BLOSC_MAX_OVERHEAD);
    const int size = blosc_compress(5, 1, 2, n, in.data(), out.data(), out.size());
    out.resize(size_t(size));
    return out;
}

TEST_F(ZarrReaderTest, TruncatedAndWrongSizeChunksNameTheFile) {
    const fs::path b = copyOf("blosc-lz4-shuffle.zarr");
    auto chunk = readBytes(b / "0.0.0");
    chunk.resize(chunk.size() / 2);
    writeVector(b / "0.0.0", chunk);
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(b, ReaderOptions{}), 7); },
                             b / "0.0.0", "corrupt blosc chunk");
    writeVector(b / "0.0.0", bloscOf(100));  // a chunk is 3*4*5*2 = 120 bytes
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(b, ReaderOptions{}), 7); },
                             b / "0.0.0", "blosc chunk decompresses to 100 bytes, expected 120");

    const fs::path z = copyOf("zlib.zarr");
    auto zc = readBytes(z / "0.1.0");
    zc.resize(zc.size() - 6);
    writeVector(z / "0.1.0", zc);
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(z, ReaderOptions{}), 3); },
                             z / "0.1.0", "corrupt or truncated zlib chunk");
    writeVector(z / "0.1.0", zlibOf(118));
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(z, ReaderOptions{}), 3); },
                             z / "0.1.0", "zlib chunk decompresses to 118 bytes, expected 120");
    writeVector(z / "0.1.0", zlibOf(4000));
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(z, ReaderOptions{}), 3); },
                             z / "0.1.0", "zlib chunk decompresses to more than 120 bytes");

    const fs::path s = copyOf("zstd.zarr");
    writeText(s / "0.0.1", "not zstd at all");
    expectError<FormatError>([&] { readAll(*std::make_unique<ZarrReader>(s, ReaderOptions{}), 7); },
                             s / "0.0.1", "corrupt zstd chunk");
}

std::string zarray(const std::string& shape, const std::string& chunks,
                   const std::string& dtype = "<u2", const std::string& compressor = "null") {
    return fmt::format(R"({{"zarr_format": 2, "shape": {}, "chunks": {}, "dtype": "{}",
        "compressor": {}, "fill_value": 0, "order": "C", "filters": null}})",
                       shape, chunks, dtype, compressor);
}

TEST_F(ZarrReaderTest, HostileMetadataIsOneLineNamingTheFile) {
    const fs::path d = mScratch / "bad.zarr";
    fs::create_directories(d);
    // Nothing Zarr in it.
    expectError<FormatError>([&] { openVolume(d, {}); }, d / ".zarray",
                             "missing: not a Zarr folder");
    const fs::path meta = d / ".zarray";
    auto refused = [&](const std::string& text, const std::string& mentions) {
        writeText(meta, text);
        expectError<FormatError>([&] { ZarrReader r(d, {}); }, meta, mentions);
    };
    refused(zarray("[2147483647, 2147483647, 2147483647]", "[64, 64, 64]"), "hold more than");
    refused(zarray("[10, 10, 10]", "[2147483647, 2147483647, 2147483647]"),
            "take more than 2 GiB each");
    refused(zarray("[10000000000000000000, 10, 10]", "[1, 1, 1]"), "'shape' entry");
    refused(zarray("[-1, 10, 10]", "[1, 1, 1]"), "'shape' entry");
    refused(zarray("[10, 10]", "[1, 1, 1]"), "do not match shape");
    refused(zarray("[10, 10, 10, 10, 10, 10]", "[1, 1, 1, 1, 1, 1]"), "6-dimensional");
    refused(zarray("[10, 10, 10]", "[2, 2, 2]", "<u8"), "dtype '<u8' is not supported");
    refused(zarray("[10, 10, 10]", "[2, 2, 2]", "<u2", R"({"id": "lzma"})"),
            "compressor 'lzma' is not supported");
    refused(zarray("[4096, 4096, 4096]", "[1, 1, 1]"), "chunks per z-row");
    refused(
        "{\"zarr_format\": 2, \"shape\": " + std::string(200, '[') + std::string(200, ']') + "}",
        "nested deeper");
    refused("{\"zarr_format\": 2, \"shape\": [1,", "not valid JSON");
    refused("[1, 2]", "not a valid JSON object");
    // A group whose multiscale names a dataset without .zarray.
    fs::remove(meta);
    writeText(d / ".zgroup", R"({"zarr_format": 2})");
    writeText(d / ".zattrs", R"({"multiscales": [{"axes": ["z", "y", "x"],
        "datasets": [{"path": "0"}]}]})");
    expectError<FormatError>([&] { openVolume(d, {}); }, d / "0" / ".zarray", "missing");
    writeText(d / ".zattrs", R"({"multiscales": [{"datasets": [{"path": "../../etc"}]}]})");
    expectError<FormatError>([&] { openVolume(d, {}); }, d / ".zattrs", "leaves the group");
}

// Randomly changed or cut metadata and chunk files: each array reads to its end or fails with a
// voxwall error (as MutatedInputTest does for the file formats).
TEST_F(ZarrReaderTest, MutatedMetadataAndChunksFailCleanly) {
    std::mt19937 rng(4321);
    int failed = 0;
    const std::pair<const char*, const char*> targets[] = {{"blosc-zstd-shuffle.zarr", ".zarray"},
                                                           {"blosc-lz4-bitshuffle.zarr", "1.1.1"},
                                                           {"zlib.zarr", "0.0.0"},
                                                           {"zstd.zarr", "2.2.2"},
                                                           {"gzip.zarr", "1.0.2"},
                                                           {"ome.zarr", ".zattrs"},
                                                           {"v3-ome.zarr", "zarr.json"},
                                                           {"v3-transpose.zarr", "zarr.json"}};
    for (const auto& [array, file] : targets) {
        const fs::path dir = copyOf(array);
        const auto seed = readBytes(dir / file);
        for (int iter = 0; iter < mutation::mutationCount(); ++iter) {
            const auto b = mutation::mutant(seed, iter, rng);
            writeBytes(dir / file, b.data(), b.size());
            try {
                ReaderOptions o;  // a window given: no percentile pass over a huge float volume
                o.window = std::array<double, 2>{-1000.0, 1000.0};
                auto r = openVolume(dir, o);
                // Missing chunks are the fill value: a mutated shape may describe a large volume
                // of few files, legitimately; its first slab is read then.
                if (r->info().totalBytes() <= (64u << 20)) {
                    readAll(*r, 2);
                } else if (r->info().sliceBytes() <= (64u << 20)) {
                    std::vector<std::byte> slice(r->info().sliceBytes());
                    r->readSlices(0, 1, slice);
                }
            } catch (const InternalError& e) {
                ADD_FAILURE() << "internal error on " << array << "/" << file << ": " << e.what();
            } catch (const Error&) {
                ++failed;
            } catch (const std::exception& e) {
                ADD_FAILURE() << "non-voxwall exception on " << array << "/" << file << ": "
                              << e.what();
            }
        }
    }
    EXPECT_GT(failed, 0);
}

TEST_F(ZarrReaderTest, UrlsAreRefused) {
    for (const std::string url : {"https://example.org/data.zarr", "http://host/a.zarr",
                                  "s3://bucket/brain.zarr", "gs://bucket/x.zarr"})
        expectError<IoError>([&] { openVolume(url, {}); }, url, "only local folders are read");
}

}  // namespace
}  // namespace voxwall::io::test
