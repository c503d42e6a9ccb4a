// voxwall/io/ReadLimits.h — what a file of N bytes can hold, and buffers that cost memory only
// as data arrives.
//
// A header's sizes are not trusted (docs/ARCHITECTURE.md, "Trust"): after checkDims bounds them,
// each reader compares the bytes they need with what its file can hold — the file size for raw
// data, at most kDeflateMaxRatio times the compressed size for zlib streams (gzip, PNG, Deflate
// TIFF) — before allocating for them. Buffers for samples are LazyBuffers: allocated uninitialised,
// so the pages of a large slab become resident only as a decoder writes into them, and a stream
// that ends early never costs the memory its header claimed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

namespace voxwall::io {

/// Deflate's largest possible expansion: a 258-byte match costs at least 2 bits (zlib's
/// documentation: "the maximum compression factor is 1032:1").
inline constexpr uint64_t kDeflateMaxRatio = 1032;

/// The most bytes a zlib/gzip stream of `compressedBytes` bytes can inflate to (with headroom
/// for stream headers), saturating instead of wrapping.
constexpr uint64_t maxInflated(uint64_t compressedBytes) {
    uint64_t r = 0;
    if (__builtin_mul_overflow(compressedBytes, kDeflateMaxRatio, &r)) return UINT64_MAX;
    return r > UINT64_MAX - 65536 ? UINT64_MAX : r + 65536;
}

/// FormatError naming `file` when one slice of `sliceBytes` bytes (`what`: "100000x100000
/// uint8") cannot be held in memory: a slice may take at most a quarter of the memory this
/// process may use (physical memory, or a lower ulimit -v / -d), so that two slabs of slices of
/// a format that cannot be read in parts fit (the converter's own bound is --memory-mb).
void checkSliceFits(const std::filesystem::path& file, uint64_t sliceBytes,
                    const std::string& what);

/// Bytes that are allocated but not initialised: large ones are mapped lazily by the kernel and
/// become resident only where written.
class LazyBuffer {
  public:
    LazyBuffer() = default;
    explicit LazyBuffer(size_t n) { resize(n); }
    /// Contents are undefined after a resize that changes the size.
    void resize(size_t n) {
        if (n == mSize) return;
        mData.reset();
        mData.reset(n ? new std::byte[n] : nullptr);  // new T[n], not new T[n](): not zeroed
        mSize = n;
    }
    std::byte* data() { return mData.get(); }
    const std::byte* data() const { return mData.get(); }
    size_t size() const { return mSize; }
    std::span<std::byte> span() { return {mData.get(), mSize}; }
    std::span<const std::byte> span() const { return {mData.get(), mSize}; }

  private:
    std::unique_ptr<std::byte[]> mData;
    size_t mSize = 0;
};

}  // namespace voxwall::io
