// voxwall/test/TiffPatch.h — changing one entry of a TIFF file's bytes, to make a file libtiff
// would not write (test support, header-only).
#pragma once

#include <cstdint>
#include <cstring>

namespace voxwall::test {

/// Sets the SHORT value of every `tag` entry in the first directory of the little-endian classic
/// TIFF in bytes[0, size) to `value` (e.g. Compression 259 to an unknown scheme).
inline void setTiffShortTag(void* bytes, uint16_t tag, uint16_t value) {
    auto* b = static_cast<unsigned char*>(bytes);
    uint32_t ifd;
    std::memcpy(&ifd, b + 4, 4);
    uint16_t n;
    std::memcpy(&n, b + ifd, 2);
    for (uint16_t i = 0; i < n; ++i) {
        uint16_t t;
        std::memcpy(&t, b + ifd + 2 + 12 * i, 2);
        if (t == tag) std::memcpy(b + ifd + 2 + 12 * i + 8, &value, 2);
    }
}

}  // namespace voxwall::test
