#include "voxwall/wavelet/HaarPyramid.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "voxwall/core/Error.h"
#include "voxwall/test/BoxMean.h"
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
std::vector<int32_t> reconstruct(const std::vector<std::vector<int32_t>>& bands, Vec3i dims,
                                 int levels, int level) {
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
        for (int j = 0; j <= levels; ++j)
            EXPECT_EQ(bands[size_t(j)].size(), HaarPyramid::bandSize(d, levels, j));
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
        const auto [maxErr, bias] = voxwall::test::boxMeanError(
            d, s, cd,
            [&](int64_t x, int64_t y, int64_t z) { return orig[size_t((z * d.y + y) * d.x + x)]; },
            [&](int64_t x, int64_t y, int64_t z) {
                return coarse[size_t((z * cd.y + y) * cd.x + x)];
            });
        EXPECT_LE(maxErr, 1.5) << "level " << level;
        EXPECT_LT(std::abs(bias), 0.1) << "level " << level;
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
    EXPECT_THROW(wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::Detail, 3, back),
                 FormatError);
    std::vector<int32_t> wrongSize(v.size() + 1);
    coded.clear();
    wavelet::encodeBand<int32_t>(v, wavelet::BandKind::Detail, 3, 1, coded);
    EXPECT_THROW(wavelet::decodeBand<int32_t>(coded, wavelet::BandKind::Detail, 3, wrongSize),
                 FormatError);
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
    for (size_t i = 0; i < wide.size(); ++i)
        wide[i] = ((i ^ (i >> 4) ^ (i >> 8)) & 1) ? 255 : (i % 7 == 0 ? 0 : int32_t(i % 256));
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

namespace {

// The inverse step as first written, axis by axis over the whole block (insert the octants, undo
// z, then y, then x, each a strided pass): the specification the fused inverse must equal, value
// for value, including C's wrap-around on values no real brick has.
template <class C>
void unliftRow(const C* lo, const C* hi, C* a, C* b, int64_t n, int parity) {
    for (int64_t x = 0; x < n; ++x) {
        const C c = C((x + parity) & 1);
        const C h = hi[x];
        const C s = C(2 * lo[x] + ((h + c) & 1) - c);
        a[x] = C(C(s + h) >> 1);
        b[x] = C(C(s - h) >> 1);
    }
}

template <class C>
std::vector<C> referenceInverseStep(const std::vector<C>& low, Vec3i h,
                                    const std::vector<C>& details) {
    const Vec3i d = h * 2;
    const int64_t nx = d.x, ny = d.y, nz = d.z, hx = h.x, hy = h.y, hz = h.z, plane = nx * ny;
    std::vector<C> buf(size_t(d.product())), tmp(buf.size());
    for (int o = 0; o < 8; ++o) {
        const C* src = o == 0 ? low.data() : details.data() + size_t(o - 1) * size_t(h.product());
        for (int64_t z = 0; z < hz; ++z)
            for (int64_t y = 0; y < hy; ++y)
                for (int64_t x = 0; x < hx; ++x)
                    buf[size_t(((z + (o & 4 ? hz : 0)) * ny + y + (o & 2 ? hy : 0)) * nx + x +
                               (o & 1 ? hx : 0))] = src[(z * hy + y) * hx + x];
    }
    for (int64_t k = 0; k < hz; ++k)
        for (int64_t y = 0; y < ny; ++y) {
            C* a = tmp.data() + (2 * k * ny + y) * nx;
            unliftRow(buf.data() + (k * ny + y) * nx, buf.data() + ((hz + k) * ny + y) * nx, a,
                      a + plane, nx, int((y + k) & 1));
        }
    for (int64_t z = 0; z < nz; ++z)
        for (int64_t j = 0; j < hy; ++j) {
            C* a = buf.data() + (z * ny + 2 * j) * nx;
            unliftRow(tmp.data() + (z * ny + j) * nx, tmp.data() + (z * ny + hy + j) * nx, a,
                      a + nx, nx, int((j + z) & 1));
        }
    for (int64_t z = 0; z < nz; ++z)
        for (int64_t y = 0; y < ny; ++y) {
            const C* lo = buf.data() + (z * ny + y) * nx;
            C* row = tmp.data() + (z * ny + y) * nx;
            for (int64_t i = 0; i < hx; ++i) {
                const C c = C((i + ((y + z) & 1)) & 1);
                const C hh = lo[hx + i];
                const C s = C(2 * lo[i] + ((hh + c) & 1) - c);
                row[2 * i] = C(C(s + hh) >> 1);
                row[2 * i + 1] = C(C(s - hh) >> 1);
            }
        }
    return tmp;
}

template <class C>
std::vector<C> randomValues(size_t n, int64_t lo, int64_t hi, std::mt19937& rng) {
    std::uniform_int_distribution<int64_t> dist(lo, hi);
    std::vector<C> v(n);
    for (auto& x : v) x = C(dist(rng));
    return v;
}

// Odd, flat, single-voxel and brick-like low-pass shapes.
const Vec3i kLowDims[] = {{1, 1, 1}, {1, 1, 2}, {3, 1, 1},  {1, 5, 1}, {3, 5, 7},
                          {2, 3, 2}, {8, 8, 8}, {17, 9, 5}, {32, 4, 3}};

template <class C>
void expectFusedMatchesReference(int64_t lo, int64_t hi, uint32_t seed) {
    std::mt19937 rng(seed);
    for (const Vec3i h : kLowDims) {
        const size_t oct = size_t(h.product());
        const auto low = randomValues<C>(oct, lo, hi, rng),
                   details = randomValues<C>(7 * oct, lo, hi, rng);
        std::vector<C> fused;
        wavelet::HaarPyramid<C>::inverseStep(low, h, details, fused);
        ASSERT_EQ(fused, referenceInverseStep(low, h, details)) << toString(h);
    }
}

// The fused step straight to samples, into a box inside a larger volume, against the reference
// step followed by a clamp and a copy; nothing outside the box is written.
template <class C, class T>
void expectSamplesMatchReference(C maxValue, int64_t lo, int64_t hi, uint32_t seed) {
    std::mt19937 rng(seed);
    for (const Vec3i h : kLowDims) {
        const Vec3i d = h * 2, big = d + Vec3i{3, 2, 1}, at{2, 1, 1};
        const size_t oct = size_t(h.product());
        const auto low = randomValues<C>(oct, lo, hi, rng),
                   details = randomValues<C>(7 * oct, lo, hi, rng);
        std::vector<T> got(size_t(big.product()), T(0xAB));
        T* origin = got.data() + (at.z * big.y + at.y) * big.x + at.x;
        wavelet::HaarPyramid<C>::inverseStepToSamples(low, h, details, origin, big.x, big.x * big.y,
                                                      maxValue);
        const auto ref = referenceInverseStep(low, h, details);
        std::vector<T> expect(got.size(), T(0xAB));
        for (int64_t z = 0; z < d.z; ++z)
            for (int64_t y = 0; y < d.y; ++y)
                for (int64_t x = 0; x < d.x; ++x)
                    expect[size_t(((z + at.z) * big.y + y + at.y) * big.x + x + at.x)] =
                        T(std::clamp<C>(ref[size_t((z * d.y + y) * d.x + x)], C(0), maxValue));
        ASSERT_EQ(got, expect) << toString(h);
    }
}

}  // namespace

TEST(HaarPyramid, FusedInverseMatchesAxisByAxisReference) {
    // int16: the whole range (int arithmetic, wrapped alike on the way back to int16); int32: as
    // wide as three steps stay within int (each can grow a value by half again).
    expectFusedMatchesReference<int16_t>(-32768, 32767, 11);
    expectFusedMatchesReference<int16_t>(-1020, 1020, 12);
    expectFusedMatchesReference<int32_t>(-(int64_t{1} << 27), int64_t{1} << 27, 13);
    expectFusedMatchesReference<int32_t>(-262140, 262140, 14);
}

TEST(HaarPyramid, InverseToSamplesClampsLikeDecodeThenCopy) {
    expectSamplesMatchReference<int16_t, uint8_t>(255, -600, 900, 21);
    expectSamplesMatchReference<int32_t, uint16_t>(65535, -70000, 140000, 22);
}

TEST(HaarPyramid, RoundTripIsLosslessOnOddShapes) {
    // Every level's low-pass shape odd somewhere, 1x1x1 included, both coefficient widths.
    std::mt19937 rng(5);
    for (const Vec3i h : kLowDims)
        for (int levels : {1, 2}) {
            const Vec3i d = h * (int64_t{1} << levels);
            auto orig8 = randomValues<int16_t>(size_t(d.product()), 0, 255, rng);
            auto work8 = orig8;
            const auto b8 = HaarPyramid16::forward(work8, d, levels);
            std::vector<int16_t> cur8 = b8[0], next8;
            auto orig16 = randomValues<int32_t>(size_t(d.product()), 0, 65535, rng);
            auto work16 = orig16;
            const auto b16 = HaarPyramid::forward(work16, d, levels);
            std::vector<int32_t> cur16 = b16[0], next16;
            Vec3i cd = h;
            for (int j = 1; j <= levels; ++j) {
                HaarPyramid16::inverseStep(cur8, cd, b8[size_t(j)], next8);
                HaarPyramid::inverseStep(cur16, cd, b16[size_t(j)], next16);
                cur8.swap(next8);
                cur16.swap(next16);
                cd = cd * 2;
            }
            EXPECT_EQ(cur8, orig8) << toString(d);
            EXPECT_EQ(cur16, orig16) << toString(d);
        }
}

TEST(CoefficientCodec, MergedPlanesMatchEveryWidth) {
    // Zig-zag and byte planes back, for every plane count and both coefficient types, across
    // the band sizes a brick alternates between (the decoder's scratch is reused).
    std::mt19937 rng(9);
    for (size_t n : {size_t{1}, size_t{7}, size_t{4096}, size_t{3}, size_t{100003}, size_t{56}}) {
        // Each plane count of the type: the widest values it holds, low-pass and detail bands.
        auto roundTrip = [&]<class T>(T, int maxPlanes) {
            for (int planes = 1; planes <= maxPlanes; ++planes) {
                const int64_t top =
                    planes == 4 ? int64_t{0x7fffffff} : (int64_t{1} << (8 * planes)) - 1;
                const auto low = randomValues<T>(
                    n, 0, std::min<int64_t>(top, std::numeric_limits<T>::max()), rng);
                const auto det = randomValues<T>(n, -(top + 1) / 2, top / 2, rng);
                std::vector<std::byte> a, b;
                wavelet::encodeBand<T>(low, wavelet::BandKind::LowPass, planes, 1, a);
                wavelet::encodeBand<T>(det, wavelet::BandKind::Detail, planes, 1, b);
                std::vector<T> backLow(n), backDet(n);
                wavelet::decodeBand<T>(a, wavelet::BandKind::LowPass, planes, backLow);
                wavelet::decodeBand<T>(b, wavelet::BandKind::Detail, planes, backDet);
                ASSERT_EQ(backLow, low) << n << " " << planes;
                ASSERT_EQ(backDet, det) << n << " " << planes;
            }
        };
        roundTrip(int16_t{}, 2);
        roundTrip(int32_t{}, 4);
    }
}

// The plane-by-plane low-pass beyond the bricks is forward()'s low-pass octant: the same sums and
// offsets, on an even block whose coordinates are the level's.
TEST(HaarPyramid, LowPassPlaneIsTheForwardLowPass) {
    const Vec3i d{10, 6, 8};
    for (int maxValue : {255, 65535}) {
        auto block = randomBlock(d, maxValue, 11 + uint32_t(maxValue));
        std::vector<uint16_t> samples(block.begin(), block.end());
        auto work = block;
        const auto bands = HaarPyramid::forward(work, d, 1);
        const int64_t plane = d.x * d.y, half = (d.x / 2) * (d.y / 2);
        std::vector<uint16_t> out(static_cast<size_t>(half));
        for (int64_t k = 0; k < d.z / 2; ++k) {
            wavelet::lowPassPlane(samples.data() + 2 * k * plane,
                                  samples.data() + (2 * k + 1) * plane, d.x, d.y, k, 1, out.data());
            for (int64_t i = 0; i < half; ++i)
                ASSERT_EQ(int32_t(out[size_t(i)]), bands[0][size_t(k * half + i)])
                    << "plane " << k << " voxel " << i;
        }
    }
}
