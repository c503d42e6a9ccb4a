#include "voxwall/wavelet/HaarPyramid.h"

#include <gtest/gtest.h>

#include <random>

#include "voxwall/core/Error.h"
#include "voxwall/wavelet/CoefficientCodec.h"

using namespace voxwall;
using HaarPyramid = wavelet::HaarPyramid<int32_t>;
using HaarPyramid16 = wavelet::HaarPyramid<int16_t>;

namespace {

std::vector<int32_t> randomBlock(Vec3i d, int maxValue, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> dist(0, maxValue);
    std::vector<int32_t> v(size_t(d.product()));
    for (auto& x : v) x = dist(rng);
    return v;
}

// Reconstructs level `level` from the bands (coarse first).
std::vector<int32_t> reconstruct(const std::vector<std::vector<int32_t>>& bands, Vec3i dims, int levels, int level) {
    std::vector<int32_t> cur = bands[0], next;
    Vec3i d = ceilDiv(dims, int64_t{1} << levels);
    for (int j = 1; j <= levels - level; ++j) {
        HaarPyramid::inverseStep(cur, d, bands[size_t(j)], next);
        cur.swap(next);
        d = d * 2;
    }
    return cur;
}

}  // namespace

TEST(HaarPyramid, RoundTripIsLossless) {
    for (int levels : {0, 1, 2, 3}) {
        const Vec3i d{16, 8, 24};
        auto orig = randomBlock(d, 65535, 7 + uint32_t(levels));
        auto work = orig;
        auto bands = HaarPyramid::forward(work, d, levels);
        ASSERT_EQ(bands.size(), size_t(levels + 1));
        for (int j = 0; j <= levels; ++j) EXPECT_EQ(bands[size_t(j)].size(), HaarPyramid::bandSize(d, levels, j));
        EXPECT_EQ(reconstruct(bands, d, levels, 0), orig) << "levels " << levels;
    }
}

TEST(HaarPyramid, CoarseLevelIsUnbiasedBoxMean) {
    // Random 8-bit data: every level's low-pass within 1.5 of the box mean, and on average
    // within 0.1 (plain floor((a+b)/2) would be ~0.75 low per level).
    const Vec3i d{64, 64, 64};
    const int levels = 3;
    auto orig = randomBlock(d, 255, 3);
    auto work = orig;
    auto bands = HaarPyramid::forward(work, d, levels);
    for (int level = 1; level <= levels; ++level) {
        const auto coarse = reconstruct(bands, d, levels, level);
        const int64_t s = int64_t{1} << level;
        const Vec3i cd = ceilDiv(d, s);
        double sumErr = 0, maxErr = 0;
        for (int64_t z = 0; z < cd.z; ++z)
            for (int64_t y = 0; y < cd.y; ++y)
                for (int64_t x = 0; x < cd.x; ++x) {
                    double mean = 0;
                    for (int64_t k = 0; k < s; ++k)
                        for (int64_t j = 0; j < s; ++j)
                            for (int64_t i = 0; i < s; ++i)
                                mean += orig[size_t(((z * s + k) * d.y + y * s + j) * d.x + x * s + i)];
                    mean /= double(s * s * s);
                    const double err = coarse[size_t((z * cd.y + y) * cd.x + x)] - mean;
                    sumErr += err;
                    maxErr = std::max(maxErr, std::abs(err));
                }
        EXPECT_LE(maxErr, 1.5) << "level " << level;
        EXPECT_LT(std::abs(sumErr / double(cd.product())), 0.1) << "level " << level;
    }
}

TEST(HaarPyramid, ConstantBlockHasZeroDetails) {
    const Vec3i d{8, 8, 8};
    std::vector<int32_t> v(512, 77);
    auto bands = HaarPyramid::forward(v, d, 3);
    EXPECT_EQ(bands[0], std::vector<int32_t>{77});
    for (int j = 1; j <= 3; ++j)
        for (int32_t c : bands[size_t(j)]) ASSERT_EQ(c, 0);
}

TEST(CoefficientCodec, RoundTripAndCorruptionDetected) {
    std::vector<int32_t> v{0, -1, 1, 1020, -1020, 5, 262140, -262140};
    std::vector<std::byte> coded;
    wavelet::encodeBand<int32_t>(v, wavelet::BandKind::Detail, 3, 1, coded);
    std::vector<int32_t> back(v.size());
    wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::Detail, 3, back);
    EXPECT_EQ(back, v);
    coded[coded.size() / 2] ^= std::byte{0x5a};
    EXPECT_THROW(wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::Detail, 3, back), FormatError);
    std::vector<int32_t> wrongSize(v.size() + 1);
    coded.clear();
    wavelet::encodeBand<int32_t>(v, wavelet::BandKind::Detail, 3, 1, coded);
    EXPECT_THROW(wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::Detail, 3, wrongSize), FormatError);
}

TEST(CoefficientCodec, LowPassUsesTheFullSampleRange) {
    std::vector<int32_t> v{0, 1, 127, 128, 200, 255};
    std::vector<std::byte> coded;
    wavelet::encodeBand<int32_t>(v, wavelet::BandKind::LowPass, 1, 1, coded);
    std::vector<int32_t> back(v.size());
    wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::LowPass, 1, back);
    EXPECT_EQ(back, v);
}

TEST(HaarPyramid, NarrowCoefficientsMatchWideOnesFor8BitData) {
    // Extreme 8-bit data (0/255 checkerboards and ramps) must not overflow int16 coefficients.
    const Vec3i d{16, 16, 16};
    std::vector<int32_t> wide(size_t(d.product()));
    for (size_t i = 0; i < wide.size(); ++i) wide[i] = ((i ^ (i >> 4) ^ (i >> 8)) & 1) ? 255 : (i % 7 == 0 ? 0 : int32_t(i % 256));
    std::vector<int16_t> narrow(wide.begin(), wide.end());
    const auto orig = narrow;
    auto bw = HaarPyramid::forward(wide, d, 4);
    auto bn = HaarPyramid16::forward(narrow, d, 4);
    for (size_t j = 0; j < bw.size(); ++j) {
        ASSERT_EQ(bw[j].size(), bn[j].size());
        for (size_t i = 0; i < bw[j].size(); ++i) ASSERT_EQ(bw[j][i], bn[j][i]) << "band " << j;
    }
    std::vector<int16_t> cur = bn[0], next;
    Vec3i cd{1, 1, 1};
    for (int j = 1; j <= 4; ++j) {
        HaarPyramid16::inverseStep(cur, cd, bn[size_t(j)], next);
        cur.swap(next);
        cd = cd * 2;
    }
    EXPECT_EQ(cur, orig);
}
