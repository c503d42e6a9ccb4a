// ZarrSparseTest.cpp — Zarr arrays of many small chunks of which few or none have files: the
// missing ones are fill without a file opened or an index built for each, counted by the
// reader's own counters; and chunk shapes far larger than the array they tile.
#include "TestFiles.h"
#include "voxwall/io/ZarrReader.h"

namespace voxwall::io::test {
namespace {

std::string zarray(const std::string& shape, const std::string& chunks, int fill,
                   const std::string& separator = ".", const std::string& compressor = "null") {
    return fmt::format(R"({{"zarr_format": 2, "shape": {}, "chunks": {}, "dtype": "|u1",
        "compressor": {}, "fill_value": {}, "order": "C", "filters": null,
        "dimension_separator": "{}"}})",
                       shape, chunks, compressor, fill, separator);
}

TEST(ZarrSparse, OneSliceOfFourMillionMissingChunksIsFillWithoutAFileOpened) {
    TempDir d;
    const fs::path a = d / "a.zarr";
    fs::create_directories(a);
    writeText(a / ".zarray", zarray("[1, 2048, 2048]", "[1, 1, 1]", 7));
    {
        ZarrReader r(a, {});
        EXPECT_EQ(r.chunkFilesPresent(), 0u);
        std::vector<std::byte> slice(r.info().sliceBytes());
        r.readSlices(0, 1, slice);
        EXPECT_EQ(std::count(slice.begin(), slice.end(), std::byte{7}), 2048 * 2048);
        EXPECT_EQ(r.chunkFilesOpened(), 0u);
        EXPECT_EQ(r.knownValue(Box3i{{0, 0, 0}, {2048, 2048, 1}}), 7.0);
    }
    // Three chunks with files (one byte each, uncompressed): read, and only they.
    const uint8_t v[3] = {200, 201, 202};
    writeBytes(a / "0.5.9", &v[0], 1);
    writeBytes(a / "0.2047.2047", &v[1], 1);
    writeBytes(a / "0.0.0", &v[2], 1);
    writeText(a / "0.0", "not a chunk key of three axes");
    writeText(a / "0.9.99999", "outside the grid");
    ZarrReader r(a, {});
    EXPECT_EQ(r.chunkFilesPresent(), 3u);
    std::vector<std::byte> slice(r.info().sliceBytes());
    r.readSlices(0, 1, slice);
    EXPECT_EQ(r.chunkFilesOpened(), 3u);
    EXPECT_EQ(slice[5 * 2048 + 9], std::byte{200});
    EXPECT_EQ(slice[2047 * 2048 + 2047], std::byte{201});
    EXPECT_EQ(slice[0], std::byte{202});
    EXPECT_EQ(std::count(slice.begin(), slice.end(), std::byte{7}), 2048 * 2048 - 3);
    EXPECT_FALSE(r.knownValue(Box3i{{8, 4, 0}, {10, 6, 1}}));
    EXPECT_EQ(r.knownValue(Box3i{{10, 4, 0}, {2047, 6, 1}}), 7.0);
    EXPECT_EQ(r.knownValue(Box3i{{10, 6, 0}, {2047, 2047, 1}}), 7.0);
    EXPECT_FALSE(r.knownValue(Box3i{{1, 1, 0}, {2048, 2048, 1}}));
    // The same through openVolume (uint8 passes through): the converter's view.
    auto vr = openVolume(a, {});
    EXPECT_EQ(vr->knownValue(Box3i{{10, 6, 0}, {2047, 2047, 1}}), 7u);
    EXPECT_FALSE(vr->knownValue(Box3i{{0, 0, 0}, {2, 2, 1}}));
}

TEST(ZarrSparse, NestedKeysOfOneChannelOfSixteen) {
    TempDir d;
    const fs::path a = d / "c.zarr";
    fs::create_directories(a);
    writeText(a / ".zarray", zarray("[16, 1, 1024, 1024]", "[1, 1, 1, 1]", 0, "/"));
    // Chunk (c 3, z 0, y 10, x 20) and one of channel 4, which is not read.
    fs::create_directories(a / "3/0/10");
    fs::create_directories(a / "4/0/10");
    const uint8_t v = 99;
    writeBytes(a / "3/0/10/20", &v, 1);
    writeBytes(a / "4/0/10/21", &v, 1);
    ReaderOptions o;
    o.channels = {3};
    ZarrReader r(a, o);
    EXPECT_EQ(r.chunkFilesPresent(), 1u);
    std::vector<std::byte> slice(r.info().sliceBytes());
    r.readSlices(0, 1, slice);
    EXPECT_EQ(r.chunkFilesOpened(), 1u);
    EXPECT_EQ(slice[10 * 1024 + 20], std::byte{99});
    EXPECT_EQ(std::count(slice.begin(), slice.end(), std::byte{0}), 1024 * 1024 - 1);
    EXPECT_FALSE(r.knownValue(Box3i{{0, 0, 0}, {1024, 1024, 1}}));
    EXPECT_EQ(r.knownValue(Box3i{{21, 0, 0}, {1024, 1024, 1}}), 0.0);
}

TEST(ZarrSparse, ChunksFarLargerThanTheArrayAreRefusedBeforeDecoding) {
    TempDir d;
    const fs::path a = d / "big.zarr";
    fs::create_directories(a);
    // 2 GiB decoded per chunk over a one-voxel array: it decoded 2.1 GB and converted.
    writeText(a / ".zarray",
              zarray("[1, 1, 1]", "[1, 32768, 65536]", 0, ".", R"({"id": "zstd", "level": 1})"));
    writeText(a / "0.0.0", "a zstd frame would be here");
    expectError<FormatError>([&] { ZarrReader r(a, {}); }, a / ".zarray",
                             "larger than the array's shape [1,1,1] holds (1 bytes)");
    // Chunks somewhat larger than a small array, as writers choose them, read as before.
    writeText(a / ".zarray", zarray("[10, 10, 10]", "[256, 256, 256]", 5));
    fs::remove(a / "0.0.0");
    ZarrReader r(a, {});
    EXPECT_EQ(readAll(r), std::vector<std::byte>(1000, std::byte{5}));
}

}  // namespace
}  // namespace voxwall::io::test
