// voxwall/io/VolumeReader.h — the streaming input interface every format implements.
//
// A reader describes a volume (dims, sample type, spacing, channels) and hands it out as
// consecutive z-slabs, so the converter never holds the whole volume: readSlices(z0, n) fills n
// slices of dims.x*dims.y voxels each, a voxel being C = channelCount() samples, voxel-interleaved
// (channel fastest, then x, then y, then z), in the stored sample type (uint8 or uint16, native
// endian). Calls come with increasing z0 (a reader may rely on that to stream a
// compressed file forward); truncated or corrupt input throws FormatError naming the file.
// A reader whose file can be read in parts (readsRegions: raw and uncompressed files, slice
// folders of raw or TIFF slices, tiled or stripped TIFF, Zarr) also hands out regions, x and y
// ranges of a z-slab, so that the converter's memory does not grow with the slice.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "voxwall/core/Interpretation.h"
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

/// The most channels a volume may have (the store's bound).
inline constexpr int kMaxChannels = 16;

/// One channel of a volume: a name and a display colour (RGB, 0..255).
struct ChannelInfo {
    std::string name;
    std::array<uint8_t, 3> colour{255, 255, 255};
    bool operator==(const ChannelInfo&) const = default;
};

/// What the channels are (core/Interpretation.h: one enum for io, store and render).
using ::voxwall::Interpretation;
using ::voxwall::parseInterpretation;
using ::voxwall::toString;

/// Default channels for `count` channels read as `i`: Grey -> {"grey", white}; Rgb/Rgba -> R, G,
/// B (red, green, blue) [, A (white)]; Multichannel -> ch0, ch1, ... coloured green, magenta,
/// cyan, yellow, red, blue, then repeating. count must be 1..kMaxChannels.
std::vector<ChannelInfo> defaultChannels(int count, Interpretation i);

struct VolumeInfo {
    Vec3i dims;
    SampleType sampleType = SampleType::UInt8;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  ///< voxel size (mm for medical data)
    std::string format;                            ///< "raw", "nifti1", ...
    ValueMapping mapping;
    std::vector<ChannelInfo> channels{ChannelInfo{"grey"}};  ///< C = 1..kMaxChannels
    Interpretation interpretation = Interpretation::Grey;

    int channelCount() const { return int(channels.size()); }
    /// Voxels per slice (each of channelCount() samples).
    uint64_t sliceSamples() const { return uint64_t(dims.x) * uint64_t(dims.y); }
    uint64_t voxelBytes() const { return uint64_t(channelCount()) * sampleBytes(sampleType); }
    uint64_t sliceBytes() const { return sliceSamples() * voxelBytes(); }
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
    /// Whether readRegion reads only the region asked for, at a cost in memory of at most a
    /// row of it; false: only whole slices can be read (a compressed stream, a PNG).
    virtual bool readsRegions() const { return false; }
    /// Fills dst (exactly box voxels * voxelBytes()) with the voxels of `box` (inside dims), x
    /// fastest, then y, then z, channels interleaved. Boxes come with non-decreasing lo.z; those
    /// of one z range in any order. Without readsRegions, box must span whole slices.
    virtual void readRegion(const Box3i& box, std::span<std::byte> dst);
    /// The stored value every sample of `box` is known to hold without reading it (a sparse
    /// input's region with no stored data: SourceReader::knownValue); nullopt when not known.
    /// The converter skips such regions of background. Safe to call while readSlices runs.
    virtual std::optional<uint32_t> knownValue(const Box3i& box) const {
        (void)box;
        return std::nullopt;
    }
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
    std::vector<int> channels;                    ///< --channel K[,K...]; empty = every channel
    std::optional<int> time;                      ///< time series (hyperstacks, OME): --time T
    std::string series;                           ///< DICOM: --series UID
    std::optional<int> scaleLevel;                ///< OME-Zarr: --scale-level N (0 = finest)
};

/// Opens INPUT (a file or a folder); picks the format from options.format, the name and the
/// content. Throws IoError / FormatError / ValueError with the file and the problem.
/// The channels options.channels chooses of `available` (empty: all of them, 0..available-1);
/// ValueError naming `file` when one is out of range or repeated.
std::vector<int> selectChannels(const std::filesystem::path& file, const ReaderOptions& options,
                                int available);

/// For a reader that gives one channel of `available` (> 1): the one options.channels names.
/// FormatError "`what` (N channels): choose one with --channel K (0..N-1)" when none or several
/// are named; ValueError when it is out of range.
int requireOneChannel(const std::filesystem::path& file, const ReaderOptions& options,
                      int available, std::string_view what);

/// The channels a reader gives out of a file's: which (in output order) and what they are.
struct ChannelChoice {
    std::vector<int> index;             ///< of the file's channels, 1..kMaxChannels of them
    std::vector<ChannelInfo> channels;  ///< one per index
    Interpretation interpretation = Interpretation::Grey;
};

/// Applies options.channels to a file's channels `all` that together are `whole`: every channel
/// by default (FormatError when there are more than kMaxChannels), or the chosen ones. All of
/// them in order keep `whole`; R,G,B of an RGBA file are `rgb`; one channel is `grey`; any other
/// choice is `multichannel`, each channel keeping its name and colour.
ChannelChoice chooseChannels(const std::filesystem::path& file, const ReaderOptions& options,
                             const std::vector<ChannelInfo>& all, Interpretation whole);

std::unique_ptr<VolumeReader> openVolume(const std::filesystem::path& input,
                                         const ReaderOptions& options);

}  // namespace voxwall::io
