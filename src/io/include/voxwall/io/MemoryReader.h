// voxwall/io/MemoryReader.h — a volume held in memory, and volumes generated slice by slice
// (the built-in phantoms), behind the same streaming interface as the file readers.
#pragma once

#include <functional>
#include <vector>

#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class MemoryReader final : public VolumeReader {
  public:
    MemoryReader(VolumeInfo info, std::vector<std::byte> data,
                 std::filesystem::path name = "<memory>");
    const VolumeInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mName; }
    bool readsRegions() const override { return true; }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

  private:
    VolumeInfo mInfo;
    std::vector<std::byte> mData;
    std::filesystem::path mName;
};

/// Generates each slice on demand: fill(z, slice) writes the dims.x*dims.y voxels of slice z
/// (channelCount() interleaved samples each).
class GeneratedReader final : public VolumeReader {
  public:
    using SliceFn = std::function<void(int64_t z, std::span<std::byte> slice)>;
    GeneratedReader(VolumeInfo info, SliceFn fill, std::filesystem::path name);
    const VolumeInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mName; }

  private:
    VolumeInfo mInfo;
    SliceFn mFill;
    std::filesystem::path mName;
};

}  // namespace voxwall::io
