#include "voxwall/store/VolumeStore.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/Converter.h"

using namespace voxwall;
using namespace voxwall::store;
using voxwall::test::quiet;
using voxwall::test::TempDir;

namespace {

// Box-filter mean of the level-k voxel (x,y,z), with the store's edge replication beyond the
// volume.
template <class Get>
double boxMean(Get get, Vec3i dims, int k, int64_t x, int64_t y, int64_t z) {
    const int64_t s = int64_t{1} << k;
    double sum = 0;
    for (int64_t c = 0; c < s; ++c)
        for (int64_t b = 0; b < s; ++b)
            for (int64_t a = 0; a < s; ++a)
                sum += get(std::min(x * s + a, dims.x - 1), std::min(y * s + b, dims.y - 1),
                           std::min(z * s + c, dims.z - 1));
    return sum / double(s * s * s);
}

}  // namespace

TEST(VolumeStore, ReadBoxMatchesTheSourceAndReadsOnlyTouchedBricks) {
    const Vec3i d{40, 36, 50};
    auto data = test::blobVolume(d, SampleType::UInt16, 3);
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt16, data);
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(2, 2));
    VolumeStore store(tmp.path / "s");
    const Box3i box{{5, 9, 14}, {23, 30, 33}};
    for (int k = 0; k <= 2; ++k) {
        ReadStats stats;
        const auto v = store.readBox(k, box, &stats);
        EXPECT_EQ(v.box, toLevel(box, k));
        // Exactly the stored bricks that intersect the box, each read up to its level-k prefix.
        uint64_t expectBytes = 0, expectBricks = 0;
        for (const auto& b : m.bricks)
            if (!intersect(b.box, box).empty()) {
                expectBytes += b.prefixBytes[size_t(k)];
                ++expectBricks;
            }
        EXPECT_EQ(stats.bytesRead, expectBytes) << "level " << k;
        EXPECT_EQ(stats.bricksRead, expectBricks);
        if (k == 0) {
            const uint16_t* src = reinterpret_cast<const uint16_t*>(data.data());
            const uint16_t* got = reinterpret_cast<const uint16_t*>(v.data.data());
            for (int64_t z = box.lo.z; z < box.hi.z; ++z)
                for (int64_t y = box.lo.y; y < box.hi.y; ++y)
                    for (int64_t x = box.lo.x; x < box.hi.x; ++x)
                        ASSERT_EQ(got[((z - box.lo.z) * 21 + (y - box.lo.y)) * 18 + (x - box.lo.x)],
                                  src[(z * d.y + y) * d.x + x]);
        }
    }
    // Level 2 reads strictly fewer bytes than level 0 for the same box.
    ReadStats s0, s2;
    store.readBox(0, box, &s0);
    store.readBox(2, box, &s2);
    EXPECT_LT(s2.bytesRead, s0.bytesRead);
}

TEST(VolumeStore, RealMriHeadLosslessAndLevelsAreUnbiasedBoxMeans) {
    io::ReaderOptions ro;
    std::unique_ptr<io::VolumeReader> reader;
    reader = io::openVolume(VOXWALL_MRI_HEAD, ro);
    const auto info = reader->info();
    std::vector<std::byte> orig(info.totalBytes());
    reader->readSlices(0, info.dims.z, orig);
    reader = io::openVolume(VOXWALL_MRI_HEAD, ro);
    TempDir tmp;
    const Manifest m = convertVolume(*reader, tmp.path / "s", quiet(2, 3));
    EXPECT_LT(m.bytesStored(), m.bytesRaw() / 2) << "stored size must be well below raw";
    VolumeStore store(tmp.path / "s");
    EXPECT_TRUE(store.readLevel(0).data == orig);

    const Vec3i d = info.dims;
    const size_t sb = sampleBytes(info.sampleType);
    auto get = [&](int64_t x, int64_t y, int64_t z) -> double {
        const size_t i = size_t((z * d.y + y) * d.x + x);
        if (sb == 1) return double(uint8_t(orig[i]));
        uint16_t v;
        std::memcpy(&v, &orig[2 * i], 2);
        return v;
    };
    for (int k = 1; k <= 3; ++k) {
        const auto v = store.readLevel(k);
        const Vec3i ld = v.dims();
        double sumErr = 0, maxErr = 0;
        int64_t n = 0;
        for (int64_t z = 0; z < ld.z; ++z)
            for (int64_t y = 0; y < ld.y; ++y)
                for (int64_t x = 0; x < ld.x; ++x) {
                    const size_t i = size_t((z * ld.y + y) * ld.x + x);
                    double got;
                    if (sb == 1)
                        got = double(uint8_t(v.data[i]));
                    else {
                        uint16_t u;
                        std::memcpy(&u, &v.data[2 * i], 2);
                        got = u;
                    }
                    const double mean = boxMean(get, d, k, x, y, z);
                    // Empty (unstored) bricks read as 0 by design; they are all-background anyway.
                    const double err = got - mean;
                    sumErr += err;
                    maxErr = std::max(maxErr, std::abs(err));
                    ++n;
                }
        EXPECT_LE(maxErr, 1.5) << "level " << k;
        EXPECT_LT(std::abs(sumErr / double(n)), 0.1) << "level " << k;
    }
}

TEST(VolumeStore, CorruptAndTruncatedBricksGiveAClearError) {
    const Vec3i d{32, 32, 32};
    TempDir tmp;
    auto reader =
        test::memoryReader(d, SampleType::UInt8, test::blobVolume(d, SampleType::UInt8, 9));
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(1, 2));
    const auto file = brickFilePath(tmp.path / "s", m.bricks[0].path);
    auto bytes = readFile(file);
    // Flip bytes inside the coarsest chunk: the zstd checksum catches it.
    auto corrupt = bytes;
    corrupt[BrickHeader::headerBytes(2) + 10] ^= std::byte{0xff};
    corrupt[BrickHeader::headerBytes(2) + 11] ^= std::byte{0xff};
    writeFileAtomic(file, corrupt);
    VolumeStore store(tmp.path / "s");
    try {
        store.readLevel(2);
        FAIL() << "corrupt brick not detected";
    } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    }
    // Truncated file.
    writeFileAtomic(file, std::span(bytes).first(bytes.size() / 2));
    EXPECT_THROW(store.readLevel(0), FormatError);
    // Missing file.
    std::filesystem::remove(file);
    EXPECT_THROW(store.readLevel(0), IoError);
}

TEST(VolumeStore, BadLevelIsAValueError) {
    TempDir tmp;
    auto reader =
        test::memoryReader({8, 8, 8}, SampleType::UInt8, std::vector<std::byte>(512, std::byte{1}));
    convertVolume(reader, tmp.path / "s", quiet(0, 1));
    VolumeStore store(tmp.path / "s");
    EXPECT_THROW(store.readLevel(2), ValueError);
    EXPECT_THROW(store.readLevel(-1), ValueError);
}

TEST(VolumeStore, CacheServesRepeatedReadsWithoutFileReads) {
    const Vec3i d{40, 40, 40};
    TempDir tmp;
    auto reader =
        test::memoryReader(d, SampleType::UInt8, test::blobVolume(d, SampleType::UInt8, 8));
    convertVolume(reader, tmp.path / "s", quiet(2, 2));
    VolumeStore store(tmp.path / "s");
    const Box3i box{{0, 0, 0}, {25, 25, 25}};
    const auto uncached = store.readBox(1, box);
    store.setCache(std::make_shared<BrickCache>(64u << 20));
    ReadStats first, second;
    EXPECT_TRUE(store.readBox(1, box, &first).data == uncached.data);
    EXPECT_GT(first.bytesRead, 0u);
    EXPECT_EQ(first.cacheHits, 0u);
    EXPECT_EQ(first.cacheMisses, first.bricksRead);
    EXPECT_TRUE(store.readBox(1, box, &second).data == uncached.data);
    EXPECT_EQ(second.bytesRead, 0u);  // all from RAM
    EXPECT_EQ(second.cacheHits, first.cacheMisses);
    // A shifted box (a small pan) reuses the overlap and reads only the new bricks.
    ReadStats pan;
    store.readBox(1, {{10, 0, 0}, {35, 25, 25}}, &pan);
    EXPECT_GT(pan.cacheHits, 0u);
    EXPECT_LT(pan.bytesRead, first.bytesRead + 1);
    // Prefetch fills the cache for a later read at another level.
    ReadStats pre, after;
    store.prefetch(0, box, &pre);
    EXPECT_GT(pre.bytesRead, 0u);
    store.readBox(0, box, &after);
    EXPECT_EQ(after.bytesRead, 0u);
}

namespace {

// readBox assembled the plain way: each touched brick decoded whole by readBrick, clamped and
// copied into the box.
template <class T>
std::vector<std::byte> readBoxReference(const VolumeStore& store, int level, const Box3i& box0) {
    const Manifest& m = store.manifest();
    const Box3i box =
        intersect(toLevel(intersect(box0, m.volumeBox()), level), {{0, 0, 0}, m.levelDims(level)});
    std::vector<std::byte> out(size_t(box.volume()) * sizeof(T), std::byte{0});
    const Vec3i bd = ceilDiv(m.brickSize, int64_t{1} << level);
    for (const BrickRecord* b : store.bricksTouching(box0)) {
        const Vec3i origin{b->index.x * bd.x, b->index.y * bd.y, b->index.z * bd.z};
        const auto values = store.readBrick(*b, level);
        copyBrickRegion(values.data(), bd, origin, intersect(box, {origin, origin + bd}),
                        reinterpret_cast<T*>(out.data()), box, int32_t(sampleMax(m.sampleType)));
    }
    return out;
}

}  // namespace

TEST(VolumeStore, ReadBoxMatchesWholeBrickDecodeOnOddDims) {
    // Dims that are not a multiple of the brick (far bricks padded), boxes that cut bricks and
    // boxes that hold whole ones, both sample types, lossless and lossy, with and without cache.
    const Vec3i d{37, 20, 45};
    for (SampleType t : {SampleType::UInt8, SampleType::UInt16})
        for (uint32_t threshold : {0u, 30u}) {
            TempDir tmp;
            auto reader = test::memoryReader(d, t, test::blobVolume(d, t, 17));
            ConvertOptions o = quiet(2, 2);
            o.threshold = threshold;
            convertVolume(reader, tmp.path / "s", o);
            VolumeStore store(tmp.path / "s");
            const Box3i boxes[] = {store.manifest().volumeBox(),
                                   {{3, 1, 7}, {30, 19, 44}},
                                   {{12, 8, 12}, {13, 9, 13}}};
            for (int cached = 0; cached < 2; ++cached) {
                if (cached) store.setCache(std::make_shared<BrickCache>(64u << 20));
                for (const Box3i& box : boxes)
                    for (int k = 0; k <= 2; ++k) {
                        const auto expect = t == SampleType::UInt8
                                                ? readBoxReference<uint8_t>(store, k, box)
                                                : readBoxReference<uint16_t>(store, k, box);
                        EXPECT_TRUE(store.readBox(k, box).data == expect)
                            << sampleTypeName(t) << " threshold " << threshold << " box "
                            << toString(box) << " level " << k << (cached ? " cached" : "");
                        EXPECT_TRUE(store.readBox(k, box, nullptr, 1).data == expect);
                    }
            }
        }
}

TEST(BrickCache, EvictsLeastRecentlyUsedWithinTheLimit) {
    BrickCache cache(300);
    auto blob = [](size_t n) { return std::make_shared<const std::vector<std::byte>>(n); };
    cache.insert("0", 0, blob(100));
    cache.insert("1", 0, blob(100));
    cache.insert("2", 0, blob(100));
    EXPECT_NE(cache.find("0", 0), nullptr);  // "0" is now the most recent; "1" the least
    cache.insert("3", 0, blob(100));
    EXPECT_FALSE(cache.contains("1", 0));
    EXPECT_TRUE(cache.contains("0", 0));
    EXPECT_TRUE(cache.contains("3", 0));
    EXPECT_EQ(cache.stats().bytesCached, 300u);
    EXPECT_EQ(cache.stats().evictions, 1u);
    cache.insert("big", 1, blob(301));  // larger than the limit: not kept, nothing evicted
    EXPECT_FALSE(cache.contains("big", 1));
    EXPECT_EQ(cache.stats().bytesCached, 300u);
    EXPECT_EQ(cache.find("nope", 0), nullptr);
    EXPECT_EQ(cache.stats().misses, 1u);
}

TEST(VolumeStore, ReadBoxOnAFewThreadsReadsWhatOneThreadReads) {
    // --load-threads 3: three strides of the bricks instead of one task per brick; every brick
    // is still read exactly once.
    const Vec3i d{40, 36, 50};
    auto data = test::blobVolume(d, SampleType::UInt8, 5);
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt8, data);
    convertVolume(reader, tmp.path / "s", quiet(3, 2));
    VolumeStore store(tmp.path / "s");
    const Box3i box{{3, 2, 1}, {39, 35, 47}};
    ReadStats one;
    const auto ref = store.readBox(0, box, &one, 1);
    ASSERT_GT(one.bricksRead, 3u);
    for (unsigned threads : {2u, 3u, 0u}) {
        ReadStats s;
        const auto v = store.readBox(0, box, &s, threads);
        EXPECT_EQ(v.box, ref.box) << threads << " threads";
        EXPECT_TRUE(v.data == ref.data) << threads << " threads";
        EXPECT_EQ(s, one) << threads << " threads";
    }
}

TEST(ReadStats, AddAndSubtractFieldByField) {
    const ReadStats a{100, 4, 1, 2, 3}, b{30, 1, 0, 1, 2};
    ReadStats sum = a;
    sum += b;
    EXPECT_EQ(sum, (ReadStats{130, 5, 1, 3, 5}));
    EXPECT_EQ(a + b, sum);
    EXPECT_EQ(sum - b, a);
    EXPECT_NE(a, b);
}

TEST(VolumeStore, WidenBoxAddsOneLevelVoxelPerSideOnTheLevelGrid) {
    const Vec3i dims{100, 60, 40};
    // Level 0: one voxel each side, clamped at the volume's edges.
    EXPECT_EQ(widenBox({{0, 10, 5}, {50, 60, 39}}, 0, dims), (Box3i{{0, 9, 4}, {51, 60, 40}}));
    // Level 2 (4-voxel grid): lo rounded down then one cell out, hi rounded up then one out.
    EXPECT_EQ(widenBox({{9, 13, 8}, {30, 21, 16}}, 2, dims), (Box3i{{4, 8, 4}, {36, 28, 20}}));
}
