#include "voxwall/io/MemoryReader.h"

#include <cstring>

#include "voxwall/core/Error.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

MemoryReader::MemoryReader(VolumeInfo info, std::vector<std::byte> data, std::filesystem::path name)
    : mInfo(std::move(info)), mData(std::move(data)), mName(std::move(name)) {
    VOXWALL_CHECK(mData.size() == mInfo.totalBytes());
}

void MemoryReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    std::memcpy(dst.data(), mData.data() + uint64_t(z0) * mInfo.sliceBytes(), dst.size());
}

void MemoryReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    const uint64_t vb = mInfo.voxelBytes();
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * vb);
    forEachRegionRun(mInfo.dims, box, true, [&](uint64_t at, uint64_t n, uint64_t out) {
        std::memcpy(dst.data() + out * vb, mData.data() + at * vb, n * vb);
    });
}

GeneratedReader::GeneratedReader(VolumeInfo info, SliceFn fill, std::filesystem::path name)
    : mInfo(std::move(info)), mFill(std::move(fill)), mName(std::move(name)) {}

void GeneratedReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    const size_t sb = mInfo.sliceBytes();
    for (int64_t i = 0; i < count; ++i) mFill(z0 + i, dst.subspan(size_t(i) * sb, sb));
}

}  // namespace voxwall::io
