// fuzz/nifti.cpp — the NIfTI reader (src/io NiftiReader, NIfTI-1 and -2, either byte order): the
// input is a .nii file, or a .nii.gz when it starts with gzip's magic (then through GzipStream).
//
// openVolume with --format nifti --volume 0 --channel 0 (so 4D and RGB files get past the option
// checks), with windowFor's window options, then the whole volume is read when it is small
// (FuzzSupport.h).
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = voxwall::fuzz::readerOptions("nifti", true);
    const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    const auto path = voxwall::fuzz::writeInput({data, size}, gz ? "input.nii.gz" : "input.nii");
    voxwall::fuzz::openAndRead(path, voxwall::fuzz::windowFor(options, size));
    return 0;
}
