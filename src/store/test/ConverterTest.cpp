#include "voxwall/store/Converter.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/Phantom.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::store;
using voxwall::test::TempDir;

namespace {

ConvertOptions quiet(std::optional<int> depth = std::nullopt, int levels = 3) {
    ConvertOptions o;
    o.depth = depth;
    o.levels = levels;
    o.quiet = true;
    o.threads = 2;
    return o;
}

}  // namespace

class OddSizes : public ::testing::TestWithParam<std::tuple<Vec3i, SampleType, int, int>> {};

TEST_P(OddSizes, RoundTripIsByteEqualAtLevel0) {
    const auto [dims, type, depth, levels] = GetParam();
    TempDir tmp;
    auto data = test::blobVolume(dims, type, 11);
    auto reader = test::memoryReader(dims, type, data);
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(depth, levels));
    EXPECT_EQ(m.dims, dims);
    EXPECT_EQ(m.maxError, 0u);
    VolumeStore store(tmp.path / "s");
    const LevelVolume v = store.readLevel(0);
    ASSERT_EQ(v.box, m.volumeBox());
    EXPECT_TRUE(v.data == data);
    // Every level has the contract's dims.
    for (int k = 0; k <= levels; ++k)
        EXPECT_EQ(store.readLevel(k).dims(), ceilDiv(dims, int64_t{1} << k));
}

INSTANTIATE_TEST_SUITE_P(
    Store, OddSizes,
    ::testing::Values(std::make_tuple(Vec3i{1, 1, 1}, SampleType::UInt8, 0, 3),
                      std::make_tuple(Vec3i{1, 1, 1}, SampleType::UInt16, 2, 2),
                      std::make_tuple(Vec3i{13, 7, 300}, SampleType::UInt8, 3, 3),
                      std::make_tuple(Vec3i{13, 7, 300}, SampleType::UInt16, 2, 1),
                      std::make_tuple(Vec3i{61, 37, 29}, SampleType::UInt16, 1, 3),
                      std::make_tuple(Vec3i{64, 64, 64}, SampleType::UInt8, 2, 0),
                      std::make_tuple(Vec3i{33, 70, 45}, SampleType::UInt8, 4, 2)));

TEST(Converter, EmptyBricksAreSkippedAndReadAsZero) {
    // Data only in one octant at depth 1: exactly one brick stored, named by its octant path.
    const Vec3i d{32, 32, 32};
    std::vector<std::byte> data(size_t(d.product()), std::byte{0});
    // Voxel (20, 5, 30): x high, y low, z high -> octant 1 + 4 = 5.
    data[size_t((30 * 32 + 5) * 32 + 20)] = std::byte{200};
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt8, data);
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(1, 2));
    ASSERT_EQ(m.bricks.size(), 1u);
    EXPECT_EQ(m.bricks[0].path, "5");
    EXPECT_EQ(m.bricks[0].maxValue, 200u);
    EXPECT_TRUE(std::filesystem::exists(tmp.path / "s/bricks/5.vxb"));
    size_t files = 0;
    for ([[maybe_unused]] auto& e : std::filesystem::directory_iterator(tmp.path / "s/bricks"))
        ++files;
    EXPECT_EQ(files, 1u);
    VolumeStore store(tmp.path / "s");
    EXPECT_TRUE(store.readLevel(0).data == data);
}

TEST(Converter, BackgroundThresholdSkipsDimBricks) {
    const Vec3i d{16, 16, 16};
    std::vector<std::byte> data(size_t(d.product()), std::byte{3});  // all "noise" at 3
    data[0] = std::byte{9};                                          // one real voxel in brick 0
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt8, data);
    auto opt = quiet(1, 1);
    opt.background = 3;
    const Manifest m = convertVolume(reader, tmp.path / "s", opt);
    ASSERT_EQ(m.bricks.size(), 1u);
    EXPECT_EQ(m.bricks[0].path, "0");
    VolumeStore store(tmp.path / "s");
    const auto v = store.readLevel(0);
    EXPECT_EQ(v.data[0], std::byte{9});
    EXPECT_EQ(v.data[size_t(15 * 256 + 15 * 16 + 15)], std::byte{0});  // skipped brick reads 0
}

TEST(Converter, OctantPathsMatchTheDesign) {
    EXPECT_EQ(octantPath({0, 0, 0}, 1), "0");
    EXPECT_EQ(octantPath({1, 0, 0}, 1), "1");
    EXPECT_EQ(octantPath({0, 1, 0}, 1), "2");
    EXPECT_EQ(octantPath({0, 0, 1}, 1), "4");
    EXPECT_EQ(octantPath({1, 1, 1}, 1), "7");
    // Depth 2: root digit first. Index (3,0,2) = x 11, y 00, z 10 -> digits (1|0|4)=5, (1|0|0)=1.
    EXPECT_EQ(octantPath({3, 0, 2}, 2), "51");
    EXPECT_EQ(octantIndex("51", 2), (Vec3i{3, 0, 2}));
    EXPECT_EQ(octantPath({0, 0, 0}, 0), "r");
    EXPECT_FALSE(octantIndex("8", 1).has_value());
    EXPECT_FALSE(octantIndex("12", 1).has_value());
}

TEST(Converter, ThresholdReportsItsMaximumError) {
    const Vec3i d{32, 32, 32};
    auto data = test::blobVolume(d, SampleType::UInt8, 5);
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt8, data);
    auto opt = quiet(1, 3);
    opt.threshold = 4;
    const Manifest m = convertVolume(reader, tmp.path / "s", opt);
    VolumeStore store(tmp.path / "s");
    const auto v = store.readLevel(0);
    uint32_t maxErr = 0;
    for (size_t i = 0; i < data.size(); ++i)
        maxErr = std::max<uint32_t>(maxErr, uint32_t(std::abs(int(v.data[i]) - int(data[i]))));
    EXPECT_GT(maxErr, 0u);  // random data: a threshold of 4 must change something
    EXPECT_EQ(m.maxError, maxErr);
}

TEST(Converter, ExistingStoreIsRefusedUnlessForced) {
    TempDir tmp;
    auto reader =
        test::memoryReader({4, 4, 4}, SampleType::UInt8, std::vector<std::byte>(64, std::byte{1}));
    convertVolume(reader, tmp.path / "s", quiet());
    EXPECT_THROW(convertVolume(reader, tmp.path / "s", quiet()), IoError);
    auto opt = quiet();
    opt.force = true;
    EXPECT_NO_THROW(convertVolume(reader, tmp.path / "s", opt));
    // A folder that is not a store is never removed, even with --force.
    std::filesystem::create_directories(tmp.path / "other");
    { std::ofstream(tmp.path / "other/precious.txt") << "keep"; }
    EXPECT_THROW(convertVolume(reader, tmp.path / "other", opt), IoError);
    EXPECT_TRUE(std::filesystem::exists(tmp.path / "other/precious.txt"));
}

namespace {
class FailingReader final : public io::VolumeReader {
  public:
    FailingReader() {
        mInfo.dims = {16, 16, 64};
        mInfo.sampleType = SampleType::UInt8;
    }
    const io::VolumeInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override {
        if (z0 >= 32) fail<FormatError>(mPath, "truncated at slice {}", z0);
        std::memset(dst.data(), 7, dst.size());
        (void)count;
    }
    const std::filesystem::path& source() const override { return mPath; }

  private:
    io::VolumeInfo mInfo;
    std::filesystem::path mPath = "failing.raw";
};
}  // namespace

TEST(Converter, FailedConvertLeavesNoStore) {
    TempDir tmp;
    FailingReader reader;
    EXPECT_THROW(convertVolume(reader, tmp.path / "s", quiet(2, 1)), FormatError);
    EXPECT_FALSE(std::filesystem::exists(tmp.path / "s"));
}

TEST(Converter, InterruptedConvertDoesNotReadAsAStore) {
    // What a killed convert leaves: bricks but no manifest.
    TempDir tmp;
    std::filesystem::create_directories(tmp.path / "s/bricks");
    EXPECT_THROW(VolumeStore(tmp.path / "s"), FormatError);
}

TEST(Converter, DefaultDepthKeepsBricksAtMost64Cubed) {
    EXPECT_EQ(defaultDepth({64, 64, 64}), 0);
    EXPECT_EQ(defaultDepth({65, 64, 64}), 1);
    EXPECT_EQ(defaultDepth({181, 217, 181}), 2);     // 91x109x91 at depth 1 is too big
    EXPECT_EQ(defaultDepth({1024, 1024, 753}), 4);   // 64x64x48
    EXPECT_EQ(defaultDepth({1024, 1024, 3072}), 5);  // 32x32x96, not 16x16x48
    EXPECT_EQ(defaultDepth({1, 1, 1}), 0);
}

TEST(Converter, PhantomCompressesWellBelowRaw) {
    TempDir tmp;
    auto reader = io::sheppLogan3D({96, 96, 96});
    const Manifest m = convertVolume(*reader, tmp.path / "s", quiet());
    EXPECT_LT(m.bytesStored(), m.bytesRaw() / 4);
    // Levels need strictly fewer bytes as they get coarser.
    for (int k = 1; k <= m.levels; ++k) EXPECT_LT(m.bytesForLevel(k), m.bytesForLevel(k - 1));
}
