// voxwall/io/VolumeReader.h — the streaming input interface every format implements.
//
// A reader describes a volume (dims, sample type, spacing) and hands it out as consecutive
// z-slabs, so the converter never holds the whole volume: readSlices(z0, n) fills n slices of
// dims.x*dims.y samples each, x fastest, then y, then z, in the stored sample type (uint8 or
// uint16, native endian). Calls come with increasing z0 (a reader may rely on that to stream a
// compressed file forward); truncated or corrupt input throws FormatError naming the file.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"

namespace voxwall::io {

/// How stored samples map back to the values of the original data: original = slope*stored +
/// intercept. Identity for data stored as it was; set when int16/float input is windowed.
struct ValueMapping {
    double slope = 1.0;
    double intercept = 0.0;
    std::string originalType;  ///< e.g. "int16", "float32"; empty when stored as is
    std::optional<std::array<double, 2>> window;  ///< the [lo, hi] window, in original values
};

struct VolumeInfo {
    Vec3i dims;
    SampleType sampleType = SampleType::UInt8;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  ///< voxel size (mm for medical data)
    std::string format;                            ///< "raw", "nifti1", ...
    ValueMapping mapping;

    uint64_t sliceSamples() const { return uint64_t(dims.x) * uint64_t(dims.y); }
    uint64_t sliceBytes() const { return sliceSamples() * sampleBytes(sampleType); }
    uint64_t totalBytes() const { return sliceBytes() * uint64_t(dims.z); }
};

class VolumeReader {
  public:
    virtual ~VolumeReader() = default;
    virtual const VolumeInfo& info() const = 0;
    /// Fills dst (exactly count * info().sliceBytes() bytes) with slices [z0, z0+count).
    virtual void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) = 0;
    /// The input, for messages.
    virtual const std::filesystem::path& source() const = 0;
};

/// What the command line says about the input; a format reader uses what applies to it.
struct ReaderOptions {
    std::string format;                           ///< "" = detect from name and content
    std::optional<Vec3i> dims;                    ///< raw: --dims X,Y,Z (X,Y for raw slice folders)
    std::optional<SampleType> type;               ///< raw: --type; windowed inputs: output type
    bool bigEndian = false;                       ///< raw: --big-endian
    uint64_t headerBytes = 0;                     ///< raw: bytes to skip at the start
    std::optional<std::array<double, 2>> window;  ///< --window LO,HI for int16/float input
    std::optional<int> volume;                    ///< 4D input: --volume N
    std::optional<int> channel;                   ///< RGB input: --channel N
    std::string series;                           ///< DICOM: --series UID
};

/// Opens INPUT (a file or a folder); picks the format from options.format, the name and the
/// content. Throws IoError / FormatError / ValueError with the file and the problem.
std::unique_ptr<VolumeReader> openVolume(const std::filesystem::path& input,
                                         const ReaderOptions& options);

}  // namespace voxwall::io
