// voxwall/core/Checked.h — overflow-checked arithmetic and the bounds on sizes read from files.
//
// Sizes from files are untrusted: a header's dims, counts and byte sizes are first bounded by
// what can exist (checkDims), their products computed without wrapping (checkedMul), and only then
// compared with what the file can hold. Every reader and the store use these, so that one limit
// holds everywhere (docs/ROBUSTNESS.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "voxwall/core/Error.h"
#include "voxwall/core/Vec3.h"

namespace voxwall {

/// Largest extent of one axis of a volume, a brick or an image: 2^31 - 1.
inline constexpr int64_t kMaxDim = (int64_t{1} << 31) - 1;
/// Largest voxel count of a volume: 2^48 (256 T voxels).
inline constexpr int64_t kMaxVoxels = int64_t{1} << 48;

/// a * b, or nullopt where it does not fit int64_t.
constexpr std::optional<int64_t> mulChecked(int64_t a, int64_t b) {
    int64_t r = 0;
    if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
    return r;
}
/// a + b, or nullopt where it does not fit int64_t.
constexpr std::optional<int64_t> addChecked(int64_t a, int64_t b) {
    int64_t r = 0;
    if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
    return r;
}
/// a + b for byte counts, or nullopt where it wraps.
constexpr std::optional<uint64_t> addChecked(uint64_t a, uint64_t b) {
    uint64_t r = 0;
    if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
    return r;
}

/// x*y*z, or nullopt where it does not fit int64_t.
constexpr std::optional<int64_t> productChecked(Vec3i v) {
    const auto xy = mulChecked(v.x, v.y);
    return xy ? mulChecked(*xy, v.z) : std::nullopt;
}

/// Bounds dims read from `file` (what: "dims", "brick size", ...): every axis in [1, kMaxDim] and
/// the voxel count at most kMaxVoxels; FormatError naming the file otherwise. Returns the count.
inline int64_t checkDims(const std::filesystem::path& file, Vec3i dims, const char* what = "dims") {
    for (int a = 0; a < 3; ++a)
        if (dims[a] < 1 || dims[a] > kMaxDim)
            fail<FormatError>(file, "{} {} out of range (each axis 1..{})", what, toString(dims),
                              kMaxDim);
    const auto n = productChecked(dims);
    if (!n || *n > kMaxVoxels)
        fail<FormatError>(file, "{} {} hold more than {} voxels", what, toString(dims), kMaxVoxels);
    return *n;
}

/// count * bytesEach for a size that was bounded before (checkDims); FormatError naming the file
/// where even that overflows (a sample size from a hostile header).
inline int64_t checkedBytes(const std::filesystem::path& file, int64_t count, int64_t bytesEach) {
    const auto n = mulChecked(count, bytesEach);
    if (!n || count < 0 || bytesEach < 0)
        fail<FormatError>(file, "{} x {} bytes does not fit in 64 bits", count, bytesEach);
    return *n;
}

}  // namespace voxwall
