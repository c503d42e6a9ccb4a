// voxwall/io/StreamedReader.h — what the readers of one data stream (raw or gzipped, GzipStream)
// with interleaved channels share: NIfTI and NRRD. A subclass's constructor fills the members;
// slices and regions are then read from mData at mDataOffset, channels mKeep of mChannels kept,
// bytes swapped where mSwap says.
#pragma once

#include <memory>
#include <vector>

#include "voxwall/io/GzipStream.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class StreamedReader : public SourceReader {
  public:
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mPath; }
    /// Uncompressed data only: a gzip stream is read forward.
    bool readsRegions() const override;
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

  protected:
    explicit StreamedReader(const std::filesystem::path& path) : mPath(path) {}

    std::filesystem::path mPath;  // the header file, for messages
    std::unique_ptr<GzipStream> mData;
    SourceInfo mInfo;
    uint64_t mDataOffset = 0;  // of the chosen volume, in the (uncompressed) data stream
    bool mSwap = false;
    int64_t mChannels = 1;   // interleaved samples per voxel in the file
    std::vector<int> mKeep;  // the channels read, in order
    LazyBuffer mPixels;      // one file slice or row, when channels are picked out of it
};

}  // namespace voxwall::io
