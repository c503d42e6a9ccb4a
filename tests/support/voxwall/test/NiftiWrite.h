// voxwall/test/NiftiWrite.h — the bytes of a plain NIfTI-1 file: a 352-byte single-file header
// (unit voxel sizes, the data at offset 352) and zeroed data (test support, header-only).
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace voxwall::test {

/// A NIfTI-1 file of `datatype` (bitpix bits a sample) over dim (dim[0] the rank, then the
/// sizes of up to four axes), its header followed by `dataBytes` zero bytes.
inline std::vector<unsigned char> nifti1File(int16_t datatype, int16_t bitpix,
                                             std::array<int16_t, 5> dim, size_t dataBytes = 0) {
    std::vector<unsigned char> h(352 + dataBytes, 0);
    const int32_t size = 348;
    std::memcpy(h.data(), &size, 4);
    const int16_t d[8] = {dim[0], dim[1], dim[2], dim[3], dim[4], 1, 1, 1};
    std::memcpy(h.data() + 40, d, 16);
    std::memcpy(h.data() + 70, &datatype, 2);
    std::memcpy(h.data() + 72, &bitpix, 2);
    const float pix[8] = {1, 1, 1, 1, 1, 1, 1, 1}, off = 352;
    std::memcpy(h.data() + 76, pix, 32);
    std::memcpy(h.data() + 108, &off, 4);
    std::memcpy(h.data() + 344, "n+1", 4);
    return h;
}

}  // namespace voxwall::test
