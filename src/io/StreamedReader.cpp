// StreamedReader.cpp — interleaved slices and regions of one data stream.
#include "voxwall/io/StreamedReader.h"

#include "voxwall/core/Error.h"

namespace voxwall::io {

void StreamedReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    const size_t bytes = scalarBytes(mInfo.type);
    const uint64_t sliceBytes = mInfo.sliceSamples() * uint64_t(mChannels) * bytes;
    readChannelSlices(*mData, mDataOffset + uint64_t(z0) * sliceBytes, mInfo.sliceSamples(), bytes,
                      size_t(mChannels), mKeep, count, dst, mPixels);
    if (mSwap) byteSwap(dst, bytes);
}

bool StreamedReader::readsRegions() const {
    return !mData->compressed();
}

void StreamedReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    if (!readsRegions()) return SourceReader::readRegion(box, dst);
    const size_t bytes = scalarBytes(mInfo.type);
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * mKeep.size() * bytes);
    readChannelRegion(*mData, mDataOffset, mInfo.dims, bytes, size_t(mChannels), mKeep, box, dst,
                      mPixels);
    if (mSwap) byteSwap(dst, bytes);
}

}  // namespace voxwall::io
