// voxwall/core/Vec3.h — integer 3-vectors and half-open boxes in voxel coordinates.
//
// Boxes are half-open: [lo, hi) on each axis. Axis 0 is x (fastest in memory), 2 is z.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

namespace voxwall {

struct Vec3i {
    int64_t x = 0, y = 0, z = 0;

    constexpr int64_t& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr int64_t operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    /// x*y*z; InternalError where it overflows (dims from files are bounded first: Checked.h).
    constexpr int64_t product() const {
        int64_t xy = 0, r = 0;
        if (__builtin_mul_overflow(x, y, &xy) || __builtin_mul_overflow(xy, z, &r))
            throw InternalError(fmt::format("voxel count {}x{}x{} overflows", x, y, z));
        return r;
    }
    friend constexpr bool operator==(const Vec3i&, const Vec3i&) = default;
    friend constexpr Vec3i operator+(Vec3i a, Vec3i b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
    friend constexpr Vec3i operator-(Vec3i a, Vec3i b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
    friend constexpr Vec3i operator*(Vec3i a, int64_t s) { return {a.x * s, a.y * s, a.z * s}; }
    static constexpr Vec3i splat(int64_t v) { return {v, v, v}; }
};

/// ceil(a / b) for a >= 0, b > 0.
constexpr int64_t ceilDiv(int64_t a, int64_t b) {
    return (a + b - 1) / b;
}
constexpr Vec3i ceilDiv(Vec3i a, int64_t b) {
    return {ceilDiv(a.x, b), ceilDiv(a.y, b), ceilDiv(a.z, b)};
}
constexpr Vec3i min(Vec3i a, Vec3i b) {
    return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
constexpr Vec3i max(Vec3i a, Vec3i b) {
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}

/// Half-open box [lo, hi).
struct Box3i {
    Vec3i lo, hi;

    constexpr Vec3i size() const { return max(hi - lo, Vec3i{}); }
    constexpr bool empty() const { return hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z; }
    constexpr int64_t volume() const { return empty() ? 0 : size().product(); }
    constexpr bool contains(Vec3i p) const {
        return p.x >= lo.x && p.x < hi.x && p.y >= lo.y && p.y < hi.y && p.z >= lo.z && p.z < hi.z;
    }
    constexpr bool contains(const Box3i& b) const {
        return b.lo.x >= lo.x && b.lo.y >= lo.y && b.lo.z >= lo.z && b.hi.x <= hi.x &&
               b.hi.y <= hi.y && b.hi.z <= hi.z;
    }
    friend constexpr bool operator==(const Box3i&, const Box3i&) = default;
};

constexpr Box3i intersect(const Box3i& a, const Box3i& b) {
    return {max(a.lo, b.lo), min(a.hi, b.hi)};
}
/// Smallest box containing both; an empty operand is ignored.
constexpr Box3i unite(const Box3i& a, const Box3i& b) {
    if (a.empty()) return b;
    if (b.empty()) return a;
    return {min(a.lo, b.lo), max(a.hi, b.hi)};
}

/// The level-k box covering level-0 box b: lo floored, hi ceiled by 2^k.
constexpr Box3i toLevel(const Box3i& b, int level) {
    const int64_t s = int64_t{1} << level;
    return {{b.lo.x / s, b.lo.y / s, b.lo.z / s}, ceilDiv(b.hi, s)};
}

inline std::string toString(Vec3i v) {
    return fmt::format("{}x{}x{}", v.x, v.y, v.z);
}
inline std::string toString(const Box3i& b) {
    return fmt::format("[{},{},{})-[{},{},{})", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
}

}  // namespace voxwall
