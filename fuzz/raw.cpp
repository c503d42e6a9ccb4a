// fuzz/raw.cpp — the raw reader (src/io RawReader): the command line's --dims, --type,
// --big-endian and --header-bytes come from the input's first 24 bytes, the file is the rest.
//
//   u32 x  u32 y  u32 z  u8 type (bit 0: uint16)  u8 flags (bit 0: big-endian)  u16 unused
//   u64 header bytes  then the file's bytes
//
// openVolume with --format raw, then the whole volume is read when it is small (FuzzSupport.h).
#include <cstring>

#include "FuzzSupport.h"

namespace {

template <class T>
T getLE(const uint8_t* p) {
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(p[i]) << (8 * i);
    return T(v);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 24) return 0;
    voxwall::io::ReaderOptions o;
    o.format = "raw";
    o.dims =
        voxwall::Vec3i{getLE<uint32_t>(data), getLE<uint32_t>(data + 4), getLE<uint32_t>(data + 8)};
    o.type = data[12] & 1 ? voxwall::SampleType::UInt16 : voxwall::SampleType::UInt8;
    o.bigEndian = data[13] & 1;
    o.headerBytes = getLE<uint64_t>(data + 16);
    const auto path = voxwall::fuzz::writeInput({data + 24, size - 24}, "input.raw");
    voxwall::fuzz::openAndRead(path, o);
    return 0;
}
