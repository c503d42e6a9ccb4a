// voxwall/io/RawReader.h — headerless raw volumes (--dims X,Y,Z --type, optional --big-endian).
#pragma once

#include "voxwall/core/FileUtil.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class RawReader final : public VolumeReader {
  public:
    /// Validates that the file holds exactly headerBytes + dims.product() samples.
    RawReader(const std::filesystem::path& path, Vec3i dims, SampleType type, bool bigEndian,
              uint64_t headerBytes = 0);
    const VolumeInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mFile.path(); }
    bool readsRegions() const override { return true; }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;
    /// 0 where the file has a hole (a sparse file's unwritten bytes read as zeros).
    std::optional<uint32_t> knownValue(const Box3i& box) const override;

  private:
    InputFile mFile;
    VolumeInfo mInfo;
    bool mSwap;
    uint64_t mHeader;
};

/// Swaps each 16-bit sample in place (big-endian input on a little-endian machine).
void byteSwap16(std::span<std::byte> data);

}  // namespace voxwall::io
