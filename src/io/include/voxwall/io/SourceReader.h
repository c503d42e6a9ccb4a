// voxwall/io/SourceReader.h — a format reader's view of its file: samples of the file's own
// scalar type (int16, float32, ...), before they are mapped to the stored uint8/uint16.
//
// Every format reader implements SourceReader; toVolumeReader (WindowedReader.h) turns it into
// the VolumeReader the converter sees, passing uint8/uint16 through and windowing the rest.
// Unlike VolumeReader, a SourceReader may be asked to start again at z = 0: the default window
// needs a first streaming pass over the data.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "voxwall/core/Vec3.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

enum class ScalarType : uint8_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

/// Calls f(T{}) with T the C++ type of `t` (uint8_t, int8_t, ..., float, double) and returns
/// what it returns: the one switch over the types for code that works on samples of any type.
template <class F>
constexpr decltype(auto) withScalarType(ScalarType t, F&& f) {
    switch (t) {
        case ScalarType::UInt8:
            return f(uint8_t{});
        case ScalarType::Int8:
            return f(int8_t{});
        case ScalarType::UInt16:
            return f(uint16_t{});
        case ScalarType::Int16:
            return f(int16_t{});
        case ScalarType::UInt32:
            return f(uint32_t{});
        case ScalarType::Int32:
            return f(int32_t{});
        case ScalarType::Float32:
            return f(float{});
        case ScalarType::Float64:
            break;
    }
    return f(double{});
}

constexpr size_t scalarBytes(ScalarType t) {
    return withScalarType(t, [](auto v) { return sizeof v; });
}

/// One native-endian sample of type `t` at p, as a double.
inline double sampleAsDouble(ScalarType t, const std::byte* p) {
    return withScalarType(t, [p](auto v) {
        std::memcpy(&v, p, sizeof v);
        return double(v);
    });
}

std::string_view scalarTypeName(ScalarType t);
std::optional<ScalarType> parseScalarType(std::string_view name);

/// Reverses the byte order of each sample of `bytes` bytes in place (no-op for 1).
void byteSwap(std::span<std::byte> data, size_t bytes);

struct SourceInfo {
    Vec3i dims;
    ScalarType type = ScalarType::UInt8;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    std::string format;
    /// The file's own value scaling (NIfTI scl_slope/scl_inter, DICOM rescale): value =
    /// slope*sample + intercept. Windows are given in these values.
    double slope = 1.0;
    double intercept = 0.0;
    /// C = 1..kMaxChannels samples per voxel, voxel-interleaved (channel fastest).
    std::vector<ChannelInfo> channels{ChannelInfo{"grey"}};
    Interpretation interpretation = Interpretation::Grey;

    int channelCount() const { return int(channels.size()); }
    /// Voxels per slice (each of channelCount() samples).
    uint64_t sliceSamples() const { return uint64_t(dims.x) * uint64_t(dims.y); }
    uint64_t sliceBytes() const {
        return sliceSamples() * uint64_t(channelCount()) * scalarBytes(type);
    }
};

class SourceReader {
  public:
    virtual ~SourceReader() = default;
    virtual const SourceInfo& info() const = 0;
    /// Fills dst (count * sliceBytes()) with slices [z0, z0+count), native endian, channels
    /// voxel-interleaved. Calls come
    /// with increasing z0, except that a reader may be restarted at z0 = 0.
    virtual void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) = 0;
    virtual const std::filesystem::path& source() const = 0;
    /// As VolumeReader::readsRegions and readRegion, in the file's samples (native endian).
    virtual bool readsRegions() const { return false; }
    virtual void readRegion(const Box3i& box, std::span<std::byte> dst);
    /// For a sparse format: the value every sample of `box` (voxels, every channel) is known to
    /// hold without reading, because no stored data covers it (Zarr chunks without a file are
    /// the fill value). nullopt: not known, read it. Safe to call while readSlices runs.
    virtual std::optional<double> knownValue(const Box3i& box) const {
        (void)box;
        return std::nullopt;
    }
};

}  // namespace voxwall::io
