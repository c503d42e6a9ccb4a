// voxwall/io/NrrdReader.h — NRRD (teem's "nearly raw raster data"): `.nrrd` with the data
// attached, or a detached `.nhdr` header naming its data file.
//
// Encodings raw and gzip; either endianness; types int8..uint32, float, double. Axes: 2 or 3
// spatial axes, optionally a leading non-spatial axis (kinds RGB-color, vector, ..., or a space
// direction of "none") taken as channels: all of them, or those options.channels names (kind
// RGB-color/RGBA-color of uint8 is `rgb`/`rgba`, anything else `multichannel`), and a trailing 4th
// axis taken as volumes (options.volume). Spacing from "space directions" (vector lengths) or
// "spacings".
#pragma once

#include <memory>
#include <vector>

#include "voxwall/io/GzipStream.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class NrrdReader final : public SourceReader {
  public:
    NrrdReader(const std::filesystem::path& path, const ReaderOptions& options);
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mPath; }
    /// Uncompressed data only: a gzip stream is read forward.
    bool readsRegions() const override;
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

    static bool looksLike(const std::filesystem::path& path);

  private:
    std::filesystem::path mPath;
    std::unique_ptr<GzipStream> mData;
    SourceInfo mInfo;
    uint64_t mDataOffset = 0;  // of the chosen volume, in the (uncompressed) data stream
    bool mSwap = false;
    int64_t mChannels = 1;   // interleaved samples per voxel in the file
    std::vector<int> mKeep;  // the ones read, in order
    LazyBuffer mPixels;
};

}  // namespace voxwall::io
