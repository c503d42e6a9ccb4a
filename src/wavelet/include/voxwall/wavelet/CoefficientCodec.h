// voxwall/wavelet/CoefficientCodec.h — lossless coding of one band of integer coefficients.
//
// Signed coefficients (details) are zig-zag mapped to unsigned (0,-1,1,-2,... -> 0,1,2,3,...);
// the low-pass, which is in the sample range, is stored as it is. Values are then split into byte
// planes (all low bytes, then all next bytes, ...: the high planes of detail coefficients are
// almost all zero and compress to nearly nothing), and compressed as one zstd frame with its
// content checksum on, so a corrupt chunk is detected at decode time. `planes` is how many bytes
// each value needs: the sample size for the low-pass, 2 for the details of 8-bit data
// (|c| <= 1020), 3 for 16-bit data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace voxwall::wavelet {

enum class BandKind { LowPass, Detail };

/// Appends the coded band to `out`; returns the number of bytes appended. Values must fit in
/// `planes` bytes (unsigned for LowPass, after zig-zag for Detail).
template <class C>
size_t encodeBand(std::span<const C> values, BandKind kind, int planes, int zstdLevel,
                  std::vector<std::byte>& out);

/// Decodes a band coded by encodeBand into exactly out.size() values. Throws FormatError
/// (without a file name: the caller adds it) on corrupt, truncated or mismatched input.
template <class C>
void decodeBand(std::span<const std::byte> coded, BandKind kind, int planes, std::span<C> out);

/// Bytes per value needed for the bands of a brick of `sampleBytes`-byte samples.
constexpr int lowPlanes(size_t sampleBytes) {
    return int(sampleBytes);
}
constexpr int detailPlanes(size_t sampleBytes) {
    return sampleBytes == 1 ? 2 : 3;
}

}  // namespace voxwall::wavelet
