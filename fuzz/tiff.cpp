// fuzz/tiff.cpp — the TIFF reader (src/io TiffReader, libtiff: strips, tiles, BigTIFF, multi-page):
// the input is one .tif file.
//
// openVolume with --format tiff --channel 0 (so RGB files get past the option check) and
// windowFor's window options, then the whole volume is read when it is small (FuzzSupport.h).
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = voxwall::fuzz::readerOptions("tiff");
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.tif");
    voxwall::fuzz::openAndRead(path, voxwall::fuzz::windowFor(options, size));
    return 0;
}
