// RawSliceCodec.cpp — raw slice files: exact size check, positional read, byte swap.
#include "voxwall/io/RawSliceCodec.h"

#include <bit>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

namespace fs = std::filesystem;

RawSliceCodec::RawSliceCodec(int64_t width, int64_t height, ScalarType type, bool bigEndian,
                             uint64_t headerBytes)
    : mSwap(bigEndian != (std::endian::native == std::endian::big)), mHeader(headerBytes) {
    mLayout.width = width;
    mLayout.height = height;
    mLayout.type = type;
}

SliceLayout RawSliceCodec::probe(const fs::path& file) {
    checkRegularFile(file);
    std::error_code ec;
    const uint64_t size = fs::file_size(file, ec);
    if (ec) fail<IoError>(file, "cannot read: {}", ec.message());
    checkDims(file, {mLayout.width, mLayout.height, 1}, "`dims`");
    const uint64_t data = uint64_t(
        checkedBytes(file, mLayout.width * mLayout.height, int64_t(scalarBytes(mLayout.type))));
    if (mHeader > size)
        fail<FormatError>(file, "`headerBytes` {} is more than the file's {} bytes", mHeader, size);
    const uint64_t expected = mHeader + data;
    if (size != expected)
        fail<FormatError>(
            file, "size {} bytes does not match `dims` {},{} of {} ({} bytes expected)", size,
            mLayout.width, mLayout.height, scalarTypeName(mLayout.type), expected);
    return mLayout;
}

void RawSliceCodec::decode(const fs::path& file, const SliceLayout&, std::span<std::byte> dst) {
    InputFile f(file);
    if (f.size() < mHeader || f.size() - mHeader != dst.size())
        fail<FormatError>(
            file, "size {} bytes does not match `dims` {},{} of {} ({} bytes expected)", f.size(),
            mLayout.width, mLayout.height, scalarTypeName(mLayout.type), mHeader + dst.size());
    f.readAt(mHeader, dst);
    if (mSwap) byteSwap(dst, scalarBytes(mLayout.type));
}

void RawSliceCodec::decodeRegion(const fs::path& file, const SliceLayout&, const Box3i& rect,
                                 std::span<std::byte> dst) {
    InputFile f(file);
    const uint64_t bytes = scalarBytes(mLayout.type);
    const uint64_t data = uint64_t(mLayout.width * mLayout.height) * bytes;
    if (f.size() < mHeader || f.size() - mHeader != data)
        fail<FormatError>(
            file, "size {} bytes does not match `dims` {},{} of {} ({} bytes expected)", f.size(),
            mLayout.width, mLayout.height, scalarTypeName(mLayout.type), mHeader + data);
    const Box3i r{{rect.lo.x, rect.lo.y, 0}, {rect.hi.x, rect.hi.y, 1}};
    forEachRegionRun(
        {mLayout.width, mLayout.height, 1}, r, true, [&](uint64_t at, uint64_t n, uint64_t out) {
            f.readAt(mHeader + at * bytes, dst.subspan(size_t(out * bytes), size_t(n * bytes)));
        });
    if (mSwap) byteSwap(dst, size_t(bytes));
}

}  // namespace voxwall::io
