// fuzz/png.cpp — the PNG slice codec (src/io PngSliceCodec, libpng) through SliceStackReader: the
// input is one .png file.
//
// openVolume with --format png --channel 0 (so RGB files get past the option check), then the
// whole volume is read when it is small (FuzzSupport.h).
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = voxwall::fuzz::readerOptions("png");
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.png");
    voxwall::fuzz::openAndRead(path, options);
    return 0;
}
