// voxwall/io/NiftiReader.h — NIfTI-1 and NIfTI-2: `.nii`, `.nii.gz`, and `.hdr`/`.img` pairs
// (each part optionally gzipped), either byte order.
//
// Streams the data through zlib forward, one slab at a time. Datatypes uint8, int8, uint16,
// int16, uint32, int32, float32, float64; scl_slope/scl_inter are applied (slope 0 means none).
// 4D data needs options.volume (0-based index along dim[4..7], or dim[4] alone with channels).
// Channels: RGB24/RGBA32 (`rgb`/`rgba`) and 5D vector data (dim[5] = channels, `multichannel`),
// all of them or those options.channels names. Spacing is pixdim[1..3] in mm (xyzt_units
// metres/microns converted).
#pragma once

#include <memory>
#include <vector>

#include "voxwall/io/StreamedReader.h"

namespace voxwall::io {

class NiftiReader final : public StreamedReader {
  public:
    NiftiReader(const std::filesystem::path& path, const ReaderOptions& options);
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    /// Uncompressed data only (every channel's stream, where channels are planar).
    bool readsRegions() const override;
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

    /// True if the file starts like a NIfTI-1/2 header (either byte order, gzipped or not).
    static bool looksLike(const std::filesystem::path& path);

  private:
    bool mPlanar = false;                              // channels in dim[5], each a whole series
    std::vector<uint64_t> mPlaneOffset;                // planar: where channel mKeep[j] starts
    std::vector<std::unique_ptr<GzipStream>> mPlanes;  // planar: streams of mKeep[1..]
};

}  // namespace voxwall::io
