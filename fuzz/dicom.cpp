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
//
// The child inherits libFuzzer's crash handlers: without the hook below, a GDCM assertion in the
// child (abort) was reported by libFuzzer *in the child* as a "deadly signal", with a crash-*
// artifact written to the working folder, while the parent turned the child's exit (status 77)
// into the one-line error voxwall gives; those 14 "crashes" (docs/FUZZING.md) were that. The
// hook restores the default handlers in the child, so that it dies of the signal as it does in
// voxwall; a sanitizer report in the child (instrumented code: voxwall's, or libc calls that
// ASan intercepts) ends it with a marker line instead of libFuzzer's artifact, and the parent
// (expectOnlyInputErrors) aborts on that marker: a finding, named by the parent's input.
#include <sanitizer/common_interface_defs.h>
#include <unistd.h>

#include <csignal>
#include <cstring>

#include "ForkedCall.h"
#include "FuzzSupport.h"

namespace {

void childDeath() {
    const char* m = "\n" VOXWALL_FUZZ_CHILD_SANITIZER "\n";
    (void)!::write(STDERR_FILENO, m, std::strlen(m));
    ::_exit(86);
}

void inChild() {
    for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP})
        std::signal(sig, SIG_DFL);
    __sanitizer_set_death_callback(childDeath);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    ::setenv("VOXWALL_GDCM_TIMEOUT", "5", 0);
    voxwall::io::setForkedChildHook(inChild);
    voxwall::fuzz::childSanitizerChecked() = true;
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = voxwall::fuzz::readerOptions("dicom");
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.dcm");
    voxwall::fuzz::openAndRead(path, options);
    return 0;
}
