#include "voxwall/io/RawReader.h"

#include <bit>
#include <cstring>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/ReadLimits.h"
#include "voxwall/io/Regions.h"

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

void RawReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    const uint64_t vb = mInfo.voxelBytes();
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * vb);
    forEachRegionRun(mInfo.dims, box, true, [&](uint64_t at, uint64_t n, uint64_t out) {
        mFile.readAt(mHeader + at * vb, dst.subspan(size_t(out * vb), size_t(n * vb)));
    });
    if (mSwap) byteSwap16(dst);
}

std::optional<uint32_t> RawReader::knownValue(const Box3i& box) const {
    const Box3i b = intersect(box, {{0, 0, 0}, mInfo.dims});
    if (b.empty()) return std::nullopt;
    const uint64_t vb = mInfo.voxelBytes();
    // Per slice, the bytes from the box's first voxel to its last (a run per row would be exact,
    // but costs a call per row); one range when the box spans whole rows.
    const bool rows = b.lo.x == 0 && b.hi.x == mInfo.dims.x;
    const int64_t sx = mInfo.dims.x, sxy = sx * mInfo.dims.y;
    auto voxel = [&](int64_t x, int64_t y, int64_t z) {
        return mHeader + uint64_t(z * sxy + y * sx + x) * vb;
    };
    if (rows && b.lo.y == 0 && b.hi.y == mInfo.dims.y)
        return mFile.mayHoldData(voxel(0, 0, b.lo.z), voxel(0, 0, b.hi.z))
                   ? std::nullopt
                   : std::optional<uint32_t>(0);
    for (int64_t z = b.lo.z; z < b.hi.z; ++z)
        if (mFile.mayHoldData(voxel(b.lo.x, b.lo.y, z), voxel(b.hi.x - 1, b.hi.y - 1, z) + vb))
            return std::nullopt;
    return 0;
}

}  // namespace voxwall::io
