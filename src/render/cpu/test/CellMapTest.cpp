// CellMapTest.cpp — the CPU ray caster's own empty-space cells: ranges against brute force,
// visibility against the LUT, the distances against a brute-force chessboard distance, and
// pictures drawn with and without leaping that are the same.
#include "voxwall/render/cpu/CellMap.h"

#include <cstring>
#include <random>

#include "voxwall/render/cpu/CpuRayCaster.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render::test {
namespace {

constexpr int kE = CellMap::kEdge;

/// A volume of mostly zeros with a few bright specks and a blob: empty cells of every distance.
std::vector<std::byte> sparse(Vec3i d, uint32_t seed) {
    std::mt19937 rng(seed);
    auto v = makeVolume(d, [&](int64_t x, int64_t y, int64_t z) {
        const double dx = x - 0.3 * d.x, dy = y - 0.6 * d.y, dz = z - 0.5 * d.z;
        return uint8_t(dx * dx + dy * dy + dz * dz < 30 ? 200 : 0);
    });
    for (int i = 0; i < 6; ++i) v[rng() % v.size()] = std::byte(40 + rng() % 200);
    return v;
}

TEST(CellMap, RangesCoverTheVoxelsASampleInTheCellReads) {
    const Vec3i d{23, 17, 30};  // not multiples of the cell edge: partial cells at the ends
    std::mt19937 rng(7);
    for (SampleType type : {SampleType::UInt8, SampleType::UInt16}) {
        std::vector<std::byte> s(size_t(d.product()) * sampleBytes(type));
        std::vector<uint32_t> v(size_t(d.product()));
        for (size_t i = 0; i < v.size(); ++i) {
            v[i] = type == SampleType::UInt8 ? rng() % 256 : rng() % 65536;
            if (type == SampleType::UInt8) {
                s[i] = std::byte(v[i]);
            } else {
                const uint16_t w = uint16_t(v[i]);
                std::memcpy(&s[i * 2], &w, 2);
            }
        }
        const CellMap map(d, type, s, ThreadPool::shared());
        ASSERT_EQ(map.grid(), (Vec3i{6, 5, 8}));
        for (int64_t cz = 0; cz < 8; ++cz)
            for (int64_t cy = 0; cy < 5; ++cy)
                for (int64_t cx = 0; cx < 6; ++cx) {
                    uint32_t lo = UINT32_MAX, hi = 0;
                    for (int64_t z = cz * kE; z <= std::min(cz * kE + kE, d.z - 1); ++z)
                        for (int64_t y = cy * kE; y <= std::min(cy * kE + kE, d.y - 1); ++y)
                            for (int64_t x = cx * kE; x <= std::min(cx * kE + kE, d.x - 1); ++x) {
                                const uint32_t w = v[size_t((z * d.y + y) * d.x + x)];
                                lo = std::min(lo, w);
                                hi = std::max(hi, w);
                            }
                    const auto r = map.range({cx, cy, cz});
                    ASSERT_EQ(r[0], lo) << cx << " " << cy << " " << cz;
                    ASSERT_EQ(r[1], hi) << cx << " " << cy << " " << cz;
                }
    }
}

TEST(CellMap, DistancesAreTheChessboardDistancesBetweenEmptyAndVisibleCells) {
    const Vec3i d{61, 37, 45};
    const TransferFunction tf(
        "step", {{0, 0, 0, 0, 0}, {0.1, 1, 1, 1, 0}, {0.12, 1, 1, 1, 0.5}, {1, 1, 1, 1, 0.5}});
    for (uint32_t seed : {1u, 2u, 3u}) {
        const auto s = sparse(d, seed);
        CellMap map(d, SampleType::UInt8, s, ThreadPool::shared());
        const Vec3i g = map.grid();
        const uint8_t* dist = map.distances({1, Mode::Composite, 1.0f / 255, 0, 0}, tf);
        auto at = [&](int64_t x, int64_t y, int64_t z) {
            return dist[size_t((z * g.y + y) * g.x + x)];
        };
        int empty = 0, visible = 0;
        for (int64_t z = 0; z < g.z; ++z)
            for (int64_t y = 0; y < g.y; ++y)
                for (int64_t x = 0; x < g.x; ++x) {
                    const auto r = map.range({x, y, z});
                    // Visible: an entry the range reaches (or its neighbour) has alpha.
                    const bool vis = at(x, y, z) & 0x80;
                    if (tf.maxAlpha(r[0] / 255.0, r[1] / 255.0) > 0) {
                        ASSERT_TRUE(vis);
                    }
                    if (vis) {
                        ASSERT_GT(tf.maxAlpha(r[0] / 255.0 - 2.0 / 1023, r[1] / 255.0 + 2.0 / 1023),
                                  0);
                    }
                    // Brute force: the nearest cell of the other kind, chessboard, cap 127.
                    int best = 127;
                    for (int64_t zz = 0; zz < g.z; ++zz)
                        for (int64_t yy = 0; yy < g.y; ++yy)
                            for (int64_t xx = 0; xx < g.x; ++xx)
                                if (bool(at(xx, yy, zz) & 0x80) != vis)
                                    best = std::min<int>(
                                        best, int(std::max({std::abs(xx - x), std::abs(yy - y),
                                                            std::abs(zz - z)})));
                    ASSERT_EQ(at(x, y, z) & 0x7f, best) << x << " " << y << " " << z;
                    (vis ? visible : empty)++;
                }
        EXPECT_GT(empty, 10 * visible) << "the volume should be mostly empty space";
        EXPECT_GT(visible, 0);
    }
}

TEST(CellMap, IsoCellsAreVisibleWhereASampleCanReachTheIsoValue) {
    const Vec3i d{16, 16, 16};
    const auto s = makeVolume(d, [](int64_t x, int64_t, int64_t) { return uint8_t(x * 16); });
    CellMap map(d, SampleType::UInt8, s, ThreadPool::shared());
    const uint8_t* dist = map.distances({1, Mode::Iso, 0, 0, 130.0f}, TransferFunction());
    for (int64_t cx = 0; cx < 4; ++cx) {
        // Cell cx reads x in [4 cx, 4 cx + 4]: values up to 64 cx + 64 (240 at the end).
        const bool vis = std::min<int64_t>(64 * cx + 64, 240) >= 130;
        EXPECT_EQ(bool(dist[size_t(cx)] & 0x80), vis) << cx;
    }
}

// Leaping over empty cells changes which samples are taken, never the picture: every mode that
// leaps, both projections, both sample types, on a mostly empty volume.
TEST(CellMap, LeapingDrawsTheSamePictureWithFewerSamples) {
    const Vec3i d{61, 37, 45};
    const auto s8 = sparse(d, 5);
    std::vector<std::byte> s16(s8.size() * 2);
    for (size_t i = 0; i < s8.size(); ++i) {
        const uint16_t w = uint16_t(uint16_t(s8[i]) * 257);
        std::memcpy(&s16[i * 2], &w, 2);
    }
    for (SampleType type : {SampleType::UInt8, SampleType::UInt16})
        for (Mode mode : {Mode::Composite, Mode::Iso})
            for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective}) {
                const auto& s = type == SampleType::UInt8 ? s8 : s16;
                VolumeInfo info{d, glm::dvec3(1.0), type, {0, double(sampleMax(type))}};
                view::ViewParams vp;
                vp.rotateDeg = {25, -40, 5};
                vp.projection = proj;
                const auto m =
                    view::tileView(gridWall(1, 1, 70, 50), vp, {1, 1, 1}, 0, 0).objectToClip;
                CpuRayCaster caster(info);
                caster.setTransferFunction(TransferFunction(
                    "ramp", {{0, 0, 0, 0, 0}, {0.1, 1, 0.3, 0, 0}, {1, 1, 1, 0.5, 0.8}}));
                CellMap cells(d, type, s, ThreadPool::shared());
                auto draw = [&](bool leap, uint64_t& samples) {
                    RenderParams p;
                    p.method = Method::Raycast;
                    p.mode = mode;
                    p.iso = 0.3;
                    p.emptySpaceSkipping = leap;
                    FloatImage img{70, 50, std::vector<float>(70 * 50 * 4, 0.0f)};
                    caster.render(placeLevel(type, 0, {{0, 0, 0}, d}, d), s, m, p, img,
                                  leap ? &cells : nullptr);
                    samples = caster.lastSampleCount();
                    return img;
                };
                uint64_t with = 0, without = 0;
                const FloatImage a = draw(true, with), b = draw(false, without);
                double maxDiff = 0, sum = 0;
                for (size_t i = 0; i < a.rgba.size(); ++i) {
                    maxDiff = std::max(maxDiff, double(std::abs(a.rgba[i] - b.rgba[i])));
                    sum += b.rgba[i];
                }
                const std::string what = std::string(modeName(mode)) + " " +
                                         std::string(sampleTypeName(type)) + " " +
                                         std::to_string(int(proj));
                // Iso: a ray that lands on the surface right after a leap has no previous sample
                // to refine the crossing with (as after GL's skips), so the shading may move.
                EXPECT_LE(maxDiff, mode == Mode::Iso ? 2e-3 : 1e-5) << what;
                EXPECT_GT(sum, 10.0) << what << ": something is drawn";
                EXPECT_LT(double(with), 0.5 * double(without)) << what;
            }
}

}  // namespace
}  // namespace voxwall::render::test
