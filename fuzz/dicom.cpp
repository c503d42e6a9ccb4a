// fuzz/dicom.cpp — the DICOM reader (src/io DicomSeriesReader, GDCM): the input is one .dcm file
// (single- or multi-frame).
//
// openVolume with --format dicom --channel 0 (grey and colour files alike give one channel; no
// --volume), then the whole volume is
// read when it is small (FuzzSupport.h). GDCM runs in a forked child there, as in voxwall
// (io/ForkedCall.h): its aborts and crashes are the reader's one-line errors, not findings, and
// its coverage is not seen by libFuzzer (the child's counters die with it); what this target
// exercises is voxwall's own parsing around GDCM (the File Meta walk, the pixel-description and
// size pre-checks, frame grouping and sorting, the result's transport) and the GDCM timeout:
// VOXWALL_GDCM_TIMEOUT is set to 5 s, below libFuzzer's per-input limit.
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    ::setenv("VOXWALL_GDCM_TIMEOUT", "5", 0);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = [] {
        voxwall::io::ReaderOptions o;
        o.format = "dicom";
        o.channels = {0};
        return o;
    }();
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.dcm");
    voxwall::fuzz::openAndRead(path, options);
    return 0;
}
