#include "voxwall/io/RawReader.h"

#include <bit>
#include <cstring>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/ReadLimits.h"

namespace voxwall::io {

void byteSwap16(std::span<std::byte> data) {
    for (size_t i = 0; i + 1 < data.size(); i += 2) std::swap(data[i], data[i + 1]);
}

RawReader::RawReader(const std::filesystem::path& path, Vec3i dims, SampleType type, bool bigEndian,
                     uint64_t headerBytes)
    : mFile(path),
      mSwap(bigEndian != (std::endian::native == std::endian::big)),
      mHeader(headerBytes) {
    if (dims.x <= 0 || dims.y <= 0 || dims.z <= 0)
        fail<ValueError>(path, "`dims` must be positive, got {}", toString(dims));
    // Bounded before the product: 4194304,4194304,1048576 would wrap to 0 bytes and "match" an
    // empty file.
    const int64_t voxels = checkDims(path, dims, "`dims`");
    mInfo.dims = dims;
    mInfo.sampleType = type;
    mInfo.format = "raw";
    const uint64_t data = uint64_t(checkedBytes(path, voxels, int64_t(sampleBytes(type))));
    if (mHeader > mFile.size())
        fail<FormatError>(path, "`headerBytes` {} is more than the file's {} bytes", mHeader,
                          mFile.size());
    if (mFile.size() - mHeader != data)
        fail<FormatError>(path,
                          "size {} bytes does not match `dims` {} of {} ({} bytes expected after "
                          "{} header bytes)",
                          mFile.size(), toString(dims), sampleTypeName(type), data, mHeader);
    checkSliceFits(path, mInfo.sliceBytes(),
                   fmt::format("{}x{} {}", dims.x, dims.y, sampleTypeName(type)));
    if (sampleBytes(type) == 1) mSwap = false;
}

void RawReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    mFile.readAt(mHeader + uint64_t(z0) * mInfo.sliceBytes(), dst);
    if (mSwap) byteSwap16(dst);
}

}  // namespace voxwall::io
