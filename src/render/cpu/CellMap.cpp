// CellMap.cpp — per-cell ranges of a level volume (rows first, vectorisable passes), visibility
// from a prefix count of the LUT's visible entries, and a two-pass chessboard distance.
#include "voxwall/render/cpu/CellMap.h"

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

CellMap::CellMap(Vec3i dims, SampleType type, std::span<const std::byte> samples, ThreadPool& pool,
                 int channels)
    : mDims(dims),
      mGrid(ceilDiv(dims, kEdge)),
      mChannels(channels),
      mType(type),
      mSamples(samples),
      mPool(&pool) {
    VOXWALL_CHECK(dims.x > 0 && dims.y > 0 && dims.z > 0);
    VOXWALL_CHECK(channels >= 1 && channels <= kMaxChannels);
    VOXWALL_CHECK(samples.size() == size_t(dims.product()) * sampleBytes(type) * size_t(channels));
}

template <class T, class Cell>
void CellMap::scan(const T* data, size_t cz, const Cell& cell) const {
    const int nx = int(mDims.x), ny = int(mDims.y), nz = int(mDims.z);
    const int gx = int(mGrid.x), gy = int(mGrid.y), nc = mChannels;
    const size_t rowN = size_t(nx) * size_t(nc);  // samples in a row of voxels
    // Per row of cells (cy, cz): the minimum and maximum over the rows of voxels it reads
    // (y and z in [c * E, c * E + E], clamped), element by element (vectorised), then along x
    // per channel.
    std::vector<T> lo(rowN), hi(rowN);
    const int z0 = int(cz) * kEdge, z1 = std::min(z0 + kEdge, nz - 1);
    uint32_t l[kMaxChannels], h[kMaxChannels];
    for (int cy = 0; cy < gy; ++cy) {
        const int y0 = cy * kEdge, y1 = std::min(y0 + kEdge, ny - 1);
        const T* first = data + (size_t(z0) * size_t(ny) + size_t(y0)) * rowN;
        std::copy(first, first + rowN, lo.begin());
        std::copy(first, first + rowN, hi.begin());
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y)
                foldRow(data + (size_t(z) * size_t(ny) + size_t(y)) * rowN, lo.data(), hi.data(),
                        int(rowN));
        const size_t row = (cz * size_t(gy) + size_t(cy)) * size_t(gx);
        for (int cx = 0; cx < gx; ++cx) {
            const int x0 = cx * kEdge, x1 = std::min(x0 + kEdge, nx - 1);
            for (int ch = 0; ch < nc; ++ch) {
                T a = lo[size_t(x0 * nc + ch)], b = hi[size_t(x0 * nc + ch)];
                for (int x = x0 + 1; x <= x1; ++x) {
                    a = std::min(a, lo[size_t(x * nc + ch)]);
                    b = std::max(b, hi[size_t(x * nc + ch)]);
                }
                l[ch] = uint32_t(a);
                h[ch] = uint32_t(b);
            }
            cell(row + size_t(cx), l, h);
        }
    }
}

template <class Cell>
void CellMap::scanSlab(size_t cz, const Cell& cell) const {
    if (mType == SampleType::UInt8)
        scan(reinterpret_cast<const uint8_t*>(mSamples.data()), cz, cell);
    else
        scan(reinterpret_cast<const uint16_t*>(mSamples.data()), cz, cell);
}

template <class Cell>
void CellMap::scanAll(const Cell& cell) const {
    mPool->parallelFor(size_t(mGrid.z), [&](size_t cz) { scanSlab(cz, cell); });
}

std::array<uint32_t, 2> CellMap::range(Vec3i c, int channel) const {
    VOXWALL_CHECK(c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < mGrid.x && c.y < mGrid.y &&
                  c.z < mGrid.z);
    VOXWALL_CHECK(channel >= 0 && channel < mChannels);
    std::array<uint32_t, 2> r{UINT32_MAX, 0};
    const size_t want = index(c);
    auto cell = [&](size_t i, const uint32_t* lo, const uint32_t* hi) {
        if (i == want) r = {lo[channel], hi[channel]};
    };
    scanSlab(size_t(c.z), cell);
    return r;
}

namespace {

/// A cell byte: bit 7 set for a visible cell, the low 7 bits its distance to the nearest cell of
/// the other kind. What neighbour b says of cell c: 1 if b is of the other kind, else b's
/// distance + 1 (capped at 127).
inline uint8_t viaNeighbour(uint8_t b, uint8_t c) {
    return ((b ^ c) & 0x80) ? uint8_t(1) : uint8_t(std::min((b & 0x7f) + 1, 127));
}

/// m[x] = min(m[x], what r[x - 1], r[x], r[x + 1] say of c[x]) (vectorised).
void foldNeighbours(const uint8_t* __restrict r, const uint8_t* __restrict c, uint8_t* __restrict m,
                    int64_t n) {
    for (int64_t x = 0; x < n; ++x) {
        uint8_t v = std::min(m[x], viaNeighbour(r[x], c[x]));
        if (x > 0) v = std::min(v, viaNeighbour(r[x - 1], c[x]));
        if (x + 1 < n) v = std::min(v, viaNeighbour(r[x + 1], c[x]));
        m[x] = v;
    }
}

/// Chessboard distances to the nearest cell of the other kind, in place (cells as above, every
/// distance 127 on entry): two raster passes over the 26 neighbours (a chamfer mask of ones
/// computes the chessboard distance exactly). The neighbours in the rows and planes already
/// passed are folded in row by row, the one before in the same row in order.
void chessboard(uint8_t* d, int64_t gx, int64_t gy, int64_t gz) {
    std::vector<uint8_t> m(static_cast<size_t>(gx));
    for (int dir : {1, -1}) {
        for (int64_t zi = 0; zi < gz; ++zi)
            for (int64_t yi = 0; yi < gy; ++yi) {
                const int64_t z = dir > 0 ? zi : gz - 1 - zi, y = dir > 0 ? yi : gy - 1 - yi;
                uint8_t* row = d + (z * gy + y) * gx;
                std::fill(m.begin(), m.end(), uint8_t{127});
                auto fold = [&](int64_t ry, int64_t rz) {
                    if (ry >= 0 && ry < gy && rz >= 0 && rz < gz)
                        foldNeighbours(d + (rz * gy + ry) * gx, row, m.data(), gx);
                };
                fold(y - dir, z);  // the row before in this plane
                for (int64_t dy = -1; dy <= 1; ++dy) fold(y + dy, z - dir);  // the plane before
                for (int64_t i = 0; i < gx; ++i) {
                    const int64_t x = dir > 0 ? i : gx - 1 - i;
                    uint8_t v = m[size_t(x)];
                    if (x - dir >= 0 && x - dir < gx)
                        v = std::min(v, viaNeighbour(row[x - dir], row[x]));
                    if (v < (row[x] & 0x7f)) row[x] = uint8_t((row[x] & 0x80) | v);
                }
            }
    }
}

}  // namespace

const uint8_t* CellMap::distances(const Key& key, const TransferFunction& tf) {
    VOXWALL_CHECK(mChannels == 1);
    if (mHaveKey && key == mKey) return mDist.data();
    return distances(key, GreyCells(tf, key.mode, key.scale, key.offset, key.isoRaw));
}

const uint8_t* CellMap::distances(const Key& key, const Visible& visible) {
    VOXWALL_CHECK(!empty());
    if (mHaveKey && key == mKey) return mDist.data();
    const size_t cells = size_t(mGrid.product());
    mDist.assign(cells + 3, 0);
    if (key.mode != Mode::Mip) {
        // The ranges are made again from the samples (a pass over them, on every core) rather
        // than kept: the map stays at one byte per cell.
        scanAll([&](size_t i, const uint32_t* lo, const uint32_t* hi) {
            mDist[i] = visible(lo, hi) ? 0xff : 0x7f;
        });
    } else {
        std::fill(mDist.begin(), mDist.begin() + ptrdiff_t(cells), uint8_t{0xff});
    }
    // Per cell: for an empty cell its distance D to the nearest visible one, for a visible cell
    // 0x80 | its distance R to the nearest empty one (both chessboard, in cells, 1..127): the
    // cells within D - 1 (R - 1) of it are all empty (all visible).
    chessboard(mDist.data(), mGrid.x, mGrid.y, mGrid.z);
    mEmpty = size_t(std::count_if(mDist.begin(), mDist.begin() + ptrdiff_t(cells),
                                  [](uint8_t d) { return !(d & 0x80); }));
    mKey = key;
    mHaveKey = true;
    return mDist.data();
}

}  // namespace voxwall::render
