// fuzz/raw.cpp — the raw reader (src/io RawReader): the command line's --dims, --type,
// --big-endian and --header-bytes come from the input's first 24 bytes, the file is the rest.
//
//   u32 x  u32 y  u32 z  u8 type (bit 0: uint16)  u8 flags (bit 0: big-endian)  u16 unused
//   u64 header bytes  then the file's bytes
//
// openVolume with --format raw, then the whole volume is read when it is small (FuzzSupport.h).
#include <cstring>

#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using voxwall::fuzz::kRawHeaderBytes;
    if (size < kRawHeaderBytes) return 0;
    voxwall::io::ReaderOptions o;
    o.format = "raw";
    voxwall::fuzz::rawOptions(data, o);
    const auto path =
        voxwall::fuzz::writeInput({data + kRawHeaderBytes, size - kRawHeaderBytes}, "input.raw");
    voxwall::fuzz::openAndRead(path, o);
    return 0;
}
