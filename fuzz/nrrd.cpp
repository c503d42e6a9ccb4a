// fuzz/nrrd.cpp — the NRRD reader (src/io NrrdReader): the input is a .nrrd (data attached after
// the blank line) or a detached header; its 'data file' may name data.raw, a 4 KiB file the
// target keeps beside it. Headers naming any other folder ('/' in the name) are skipped, so
// that the fuzzer never reads files outside its scratch folder.
//
// openVolume with --format nrrd --volume 0 --channel 0, with windowFor's window options, then the
// whole volume is read when it is small (FuzzSupport.h).
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = [] {
        voxwall::io::ReaderOptions o = voxwall::fuzz::readerOptions("nrrd", true);
        std::vector<uint8_t> raw(4096);
        for (size_t i = 0; i < raw.size(); ++i) raw[i] = uint8_t(i * 7);
        voxwall::fuzz::writeInput(raw, "data.raw");
        return o;
    }();
    if (voxwall::fuzz::namesOtherFolder({reinterpret_cast<const char*>(data), size})) return 0;
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.nrrd");
    voxwall::fuzz::openAndRead(path, voxwall::fuzz::windowFor(options, size));
    return 0;
}
