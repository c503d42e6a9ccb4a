// fuzz/SeedStores.h — three small, real stores (manifest and brick files), the same on every run:
// fuzz_seeds writes their manifests as the manifest target's seeds, and the manifest target
// writes their brick files into its scratch store, so that a seed manifest (and a mutant that
// keeps its bricks) opens as a whole store (store16's Manifest::load reads the first brick).
// The stores have depths 0, 1 and 2, whose octant paths ("r", "0".."7", "00".."77") differ, so
// that one bricks/ folder holds all three.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "voxwall/store/BrickFile.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/store/OctantPath.h"

namespace voxwall::fuzz {

struct SeedStore {
    store::Manifest manifest;
    std::vector<std::pair<std::string, std::vector<std::byte>>> bricks;  ///< path, file bytes
};

namespace detail {

template <class C>
store::EncodedBrick seedBrick(Vec3i dims, int levels, SampleType type, uint32_t threshold,
                              Vec3i idx, uint32_t& lo, uint32_t& hi) {
    const int64_t top = int64_t(sampleMax(type));
    std::vector<C> v(size_t(dims.x * dims.y * dims.z));
    lo = uint32_t(top);
    hi = 0;
    for (int64_t z = 0; z < dims.z; ++z)
        for (int64_t y = 0; y < dims.y; ++y)
            for (int64_t x = 0; x < dims.x; ++x) {
                const int64_t s = (x * 7 + y * 5 + z * 3 + idx.x * 11 + idx.y * 13 + idx.z) % 200;
                const C c = C(type == SampleType::UInt8 ? s : s * 300);
                v[size_t((z * dims.y + y) * dims.x + x)] = c;
                lo = std::min(lo, uint32_t(c));
                hi = std::max(hi, uint32_t(c));
            }
    return store::encodeBrick<C>(v, dims, levels, type, threshold, 3);
}

}  // namespace detail

inline std::vector<SeedStore> seedStores() {
    struct Shape {
        Vec3i dims;
        int depth, levels;
        SampleType type;
        uint32_t threshold;
        bool mapping;
    };
    const std::vector<Shape> shapes = {
        {{16, 16, 16}, 0, 2, SampleType::UInt8, 0, false},
        {{37, 20, 9}, 1, 2, SampleType::UInt8, 4, false},
        {{30, 30, 30}, 2, 1, SampleType::UInt16, 0, true},
    };
    std::vector<SeedStore> out;
    for (const auto& s : shapes) {
        SeedStore st;
        store::Manifest& m = st.manifest;
        m.dims = s.dims;
        m.sampleType = s.type;
        m.spacing = {0.5, 1.0, 2.5};
        m.depth = s.depth;
        m.levels = s.levels;
        m.brickSize = store::brickSizeFor(s.dims, s.depth, s.levels);
        m.threshold = s.threshold;
        if (s.mapping) {
            m.mapping.slope = 0.25;
            m.mapping.intercept = -1024;
            m.mapping.originalType = "int16";
            m.mapping.window = std::array<double, 2>{-1024, 3071};
        }
        m.source = {{"input", "seed"}, {"format", "seed"}, {"tool", "fuzz_seeds"}};
        const int64_t g = m.gridSize();
        for (int64_t z = 0; z < g; ++z)
            for (int64_t y = 0; y < g; ++y)
                for (int64_t x = 0; x < g; ++x) {
                    if (g > 1 && (x + y + z) % 3 == 1) continue;  // an empty brick, not stored
                    store::BrickRecord b;
                    b.index = {x, y, z};
                    b.path = store::octantPath(b.index, m.depth);
                    b.box = m.brickBox(b.index);
                    if (b.box.empty()) continue;
                    const store::EncodedBrick e =
                        s.type == SampleType::UInt8
                            ? detail::seedBrick<int16_t>(m.brickSize, m.levels, s.type, s.threshold,
                                                         b.index, b.minValue, b.maxValue)
                            : detail::seedBrick<int32_t>(m.brickSize, m.levels, s.type, s.threshold,
                                                         b.index, b.minValue, b.maxValue);
                    m.maxError = std::max(m.maxError, e.maxError);
                    for (int k = 0; k <= m.levels; ++k)
                        b.prefixBytes.push_back(e.header.prefixBytes(k));
                    st.bricks.emplace_back(b.path, e.bytes);
                    m.bricks.push_back(std::move(b));
                }
        std::sort(m.bricks.begin(), m.bricks.end(),
                  [](const auto& a, const auto& b) { return a.path < b.path; });
        out.push_back(std::move(st));
    }
    return out;
}

}  // namespace voxwall::fuzz
