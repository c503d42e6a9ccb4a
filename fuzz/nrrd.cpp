// fuzz/nrrd.cpp — the NRRD reader (src/io NrrdReader): the input is a .nrrd (data attached after
// the blank line) or a detached header; its 'data file' may name data.raw, a 4 KiB file the
// target keeps beside it. Headers naming any other folder ('/' in the name) are skipped, so
// that the fuzzer never reads files outside its scratch folder.
//
// openVolume with --format nrrd --volume 0 --channel 0, then the whole volume is read when it is
// small (FuzzSupport.h).
#include <cctype>
#include <string>
#include <string_view>

#include "FuzzSupport.h"

namespace {

// True if a header line before the first blank line is a 'data file' naming another folder.
bool namesOtherFolder(std::string_view text) {
    size_t at = 0;
    while (at < text.size()) {
        size_t end = text.find('\n', at);
        if (end == std::string_view::npos) end = text.size();
        std::string line(text.substr(at, end - at));
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() && at > 0) return false;  // the data starts
        for (auto& c : line) c = char(std::tolower(static_cast<unsigned char>(c)));
        if ((line.rfind("data file", 0) == 0 || line.rfind("datafile", 0) == 0) &&
            line.find('/') != std::string::npos)
            return true;
        at = end + 1;
    }
    return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = [] {
        voxwall::io::ReaderOptions o;
        o.format = "nrrd";
        o.volume = 0;
        o.channel = 0;
        std::vector<uint8_t> raw(4096);
        for (size_t i = 0; i < raw.size(); ++i) raw[i] = uint8_t(i * 7);
        voxwall::fuzz::writeInput(raw, "data.raw");
        return o;
    }();
    if (namesOtherFolder({reinterpret_cast<const char*>(data), size})) return 0;
    const auto path = voxwall::fuzz::writeInput({data, size}, "input.nrrd");
    voxwall::fuzz::openAndRead(path, options);
    return 0;
}
