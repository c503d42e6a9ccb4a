// CellMap.cpp — per-cell ranges of a level volume (rows first, vectorisable passes), visibility
// from a prefix count of the LUT's visible entries, and a two-pass chessboard distance.
#include "voxwall/render/CellMap.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall::render {

namespace {

/// lo = min(lo, p), hi = max(hi, p) element by element (restrict: the compiler vectorises it).
template <class T>
void foldRow(const T* __restrict p, T* __restrict lo, T* __restrict hi, int n) {
    for (int x = 0; x < n; ++x) {
        lo[x] = std::min(lo[x], p[x]);
        hi[x] = std::max(hi[x], p[x]);
    }
}

}  // namespace

CellMap::CellMap(Vec3i dims, SampleType type, std::span<const std::byte> samples, ThreadPool& pool)
    : mDims(dims), mGrid(ceilDiv(dims, kEdge)) {
    VOXWALL_CHECK(dims.x > 0 && dims.y > 0 && dims.z > 0);
    VOXWALL_CHECK(samples.size() == size_t(dims.product()) * sampleBytes(type));
    const size_t cells = size_t(mGrid.product());
    mLo.assign(cells, 0);
    mHi.assign(cells, 0);
    const int nx = int(dims.x), ny = int(dims.y), nz = int(dims.z);
    const int gx = int(mGrid.x), gy = int(mGrid.y);
    // Per row of cells (cy, cz): the minimum and maximum over the rows of voxels it reads
    // (y and z in [c * E, c * E + E], clamped), element by element (vectorised), then along x.
    auto slab = [&]<class T>(const T* data, size_t cz) {
        std::vector<T> lo(static_cast<size_t>(nx)), hi(static_cast<size_t>(nx));
        const int z0 = int(cz) * kEdge, z1 = std::min(z0 + kEdge, nz - 1);
        for (int cy = 0; cy < gy; ++cy) {
            const int y0 = cy * kEdge, y1 = std::min(y0 + kEdge, ny - 1);
            const T* first = data + (size_t(z0) * size_t(ny) + size_t(y0)) * size_t(nx);
            std::copy(first, first + nx, lo.begin());
            std::copy(first, first + nx, hi.begin());
            for (int z = z0; z <= z1; ++z)
                for (int y = y0; y <= y1; ++y)
                    foldRow(data + (size_t(z) * size_t(ny) + size_t(y)) * size_t(nx), lo.data(),
                            hi.data(), nx);
            const size_t row = (cz * size_t(gy) + size_t(cy)) * size_t(gx);
            for (int cx = 0; cx < gx; ++cx) {
                const int x0 = cx * kEdge, x1 = std::min(x0 + kEdge, nx - 1);
                T l = lo[size_t(x0)], h = hi[size_t(x0)];
                for (int x = x0 + 1; x <= x1; ++x) {
                    l = std::min(l, lo[size_t(x)]);
                    h = std::max(h, hi[size_t(x)]);
                }
                mLo[row + size_t(cx)] = l;
                mHi[row + size_t(cx)] = h;
            }
        }
    };
    pool.parallelFor(size_t(mGrid.z), [&](size_t cz) {
        if (type == SampleType::UInt8)
            slab(reinterpret_cast<const uint8_t*>(samples.data()), cz);
        else
            slab(reinterpret_cast<const uint16_t*>(samples.data()), cz);
    });
}

namespace {

/// m[x] = min(m[x], r[x - 1], r[x], r[x + 1]) for x in [1, n - 2] (vectorised).
void foldMin3(const uint8_t* __restrict r, uint8_t* __restrict m, int64_t n) {
    for (int64_t x = 1; x < n - 1; ++x) m[x] = std::min({m[x], r[x - 1], r[x], r[x + 1]});
}

/// Chessboard distance, capped at 127, from each cell where `d` is 0 to the nearest cell where
/// it is 0 too... precisely: d holds 0 at the sources and 127 elsewhere, on a grid padded by one
/// cell of 127 on every side; afterwards each cell holds its distance to the nearest source
/// (two raster passes over the 26 neighbours: a chamfer mask of ones computes it exactly). The
/// neighbours in the rows and planes already passed are folded in row by row (vectorised), the
/// one before in the same row in order.
void chessboard(std::vector<uint8_t>& d, int64_t px, int64_t py, int64_t pz) {
    std::vector<uint8_t> m(static_cast<size_t>(px));
    const int64_t sy = px, sz = px * py;
    for (int dir : {1, -1}) {
        for (int64_t zi = 1; zi < pz - 1; ++zi)
            for (int64_t yi = 1; yi < py - 1; ++yi) {
                const int64_t z = dir > 0 ? zi : pz - 1 - zi, y = dir > 0 ? yi : py - 1 - yi;
                uint8_t* row = &d[size_t(z * sz + y * sy)];
                const uint8_t* prevRow = row - dir * sy;    // (y - dir, z)
                const uint8_t* prevPlane = row - dir * sz;  // (y, z - dir)
                std::fill(m.begin(), m.end(), uint8_t{127});
                for (const uint8_t* r : {prevRow, prevPlane - sy, prevPlane, prevPlane + sy})
                    foldMin3(r, m.data(), px);
                if (dir > 0) {
                    for (int64_t x = 1; x < px - 1; ++x)
                        row[x] = std::min<uint8_t>(
                            row[x],
                            uint8_t(std::min<int>(std::min(m[size_t(x)], row[x - 1]) + 1, 127)));
                } else {
                    for (int64_t x = px - 2; x >= 1; --x)
                        row[x] = std::min<uint8_t>(
                            row[x],
                            uint8_t(std::min<int>(std::min(m[size_t(x)], row[x + 1]) + 1, 127)));
                }
            }
    }
}

}  // namespace

const uint8_t* CellMap::distances(const Key& key, const TransferFunction& tf) {
    VOXWALL_CHECK(!empty());
    if (mHaveKey && key == mKey) return mDist.data();
    const size_t cells = size_t(mGrid.product());
    mDist.assign(cells + 3, 0);
    std::vector<uint8_t> vis8(cells);
    if (key.mode != Mode::Mip) {
        // Visible LUT entries counted up to each entry: a cell is visible when an entry its
        // range reaches (one more on each side: GL's linear LUT, float rounding) is.
        constexpr int kN = TransferFunction::kLutSize;
        std::array<int, kN + 1> prefix{};
        for (int i = 0; i < kN; ++i)
            prefix[size_t(i) + 1] = prefix[size_t(i)] + (tf.lut()[size_t(i)][3] > 0);
        for (size_t i = 0; i < cells; ++i) {
            bool vis;
            if (key.mode == Mode::Iso) {
                vis = float(mHi[i]) * (1 + 1e-6f) + 1e-3f >= key.isoRaw;
            } else {
                float u0 = float(mLo[i]) * key.scale + key.offset;
                float u1 = float(mHi[i]) * key.scale + key.offset;
                if (u1 < u0) std::swap(u0, u1);
                u0 = std::clamp(u0, 0.0f, 1.0f) * float(kN - 1);
                u1 = std::clamp(u1, 0.0f, 1.0f) * float(kN - 1);
                const int i0 = std::max(int(std::floor(u0)) - 1, 0);
                const int i1 = std::min(int(std::ceil(u1)) + 1, kN - 1);
                vis = prefix[size_t(i1) + 1] - prefix[size_t(i0)] > 0;
            }
            vis8[i] = vis;
        }
    } else {
        std::fill(vis8.begin(), vis8.end(), uint8_t{1});
    }
    // Per cell: for an empty cell its distance D to the nearest visible one, for a visible cell
    // 0x80 | its distance R to the nearest empty one (both chessboard, in cells, 1..127): the
    // cells within D - 1 (R - 1) of it are all empty (all visible).
    const int64_t gx = mGrid.x, gy = mGrid.y, gz = mGrid.z, px = gx + 2, py = gy + 2, pz = gz + 2;
    std::vector<uint8_t> toVisible(size_t(px * py * pz), 127), toEmpty(toVisible.size(), 127);
    auto padded = [&](int64_t x, int64_t y, int64_t z) {
        return size_t(((z + 1) * py + (y + 1)) * px + (x + 1));
    };
    for (int64_t z = 0; z < gz; ++z)
        for (int64_t y = 0; y < gy; ++y)
            for (int64_t x = 0; x < gx; ++x) {
                const size_t p = padded(x, y, z);
                (vis8[index({x, y, z})] ? toVisible : toEmpty)[p] = 0;
            }
    chessboard(toVisible, px, py, pz);
    chessboard(toEmpty, px, py, pz);
    for (int64_t z = 0; z < gz; ++z)
        for (int64_t y = 0; y < gy; ++y)
            for (int64_t x = 0; x < gx; ++x) {
                const size_t p = padded(x, y, z), i = index({x, y, z});
                mDist[i] = vis8[i] ? uint8_t(0x80 | std::max<uint8_t>(toEmpty[p], 1))
                                   : std::max<uint8_t>(toVisible[p], 1);
            }
    mKey = key;
    mHaveKey = true;
    return mDist.data();
}

}  // namespace voxwall::render
