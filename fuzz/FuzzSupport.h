// fuzz/FuzzSupport.h — what the libFuzzer targets share: the input as a file, the rule for
// exceptions, and a bounded read of a reader's volume.
//
// Findings are what the Trust contract (docs/ARCHITECTURE.md) forbids: a signal, a sanitizer
// report, a libFuzzer out-of-memory (-malloc_limit_mb / -rss_limit_mb), a timeout, and any
// exception other than the voxwall errors that name a bad input (FormatError, IoError, ValueError,
// RuntimeError): InternalError, std::bad_alloc, std::length_error, a json exception, ... all
// escape LLVMFuzzerTestOneInput and abort, which libFuzzer reports as a crash.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"

/// The last line a forked child writes after a sanitizer report (fuzz/dicom.cpp).
#define VOXWALL_FUZZ_CHILD_SANITIZER "voxwall-fuzz: sanitizer report in the forked child"

namespace voxwall::fuzz {

namespace fs = std::filesystem;

/// Set by the targets whose reader forks (fuzz/dicom.cpp): only there does an error that ends in
/// the child's marker line mean a sanitizer report (elsewhere a message may quote the input).
inline bool& childSanitizerChecked() {
    static bool on = false;
    return on;
}

/// Runs f(); a voxwall error that blames the input is the expected way to refuse it (printed
/// when VOXWALL_FUZZ_VERBOSE is set: to see why a seed is refused).
template <class F>
void expectOnlyInputErrors(F&& f) {
    try {
        f();
    } catch (const InternalError&) {
        throw;  // a failed internal check on hostile input is a bug: let it abort
    } catch (const Error& e) {
        // A sanitizer report in a forked child (fuzz/dicom.cpp): the parent's error carries the
        // child's last stderr line, this marker; it is a finding, not a refusal.
        static const std::string kChildDied =
            "reader ended without a result (exit status 86): " VOXWALL_FUZZ_CHILD_SANITIZER;
        const std::string_view what = e.what();
        if (childSanitizerChecked() && what.size() >= kChildDied.size() &&
            what.substr(what.size() - kChildDied.size()) == kChildDied) {
            std::fprintf(stderr, "finding in the forked child: %s\n", e.what());
            std::abort();
        }
        static const bool verbose = std::getenv("VOXWALL_FUZZ_VERBOSE") != nullptr;
        if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
    }
}

/// A private folder under $VOXWALL_FUZZ_SCRATCH, else /dev/shm (RAM), else $TMPDIR; removed at
/// a normal exit (a crash leaves it: the scripts point VOXWALL_FUZZ_SCRATCH at a folder they
/// clean).
inline const fs::path& scratchDir() {
    static const fs::path dir = [] {
        std::error_code ec;
        const char* env = std::getenv("VOXWALL_FUZZ_SCRATCH");
        fs::path base = env && *env                        ? fs::path(env)
                        : fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm")
                                                           : fs::temp_directory_path();
        fs::path d = base / ("voxwall-fuzz-" + std::to_string(::getpid()));
        fs::create_directories(d);
        std::atexit([] {
            std::error_code e;
            fs::remove_all(scratchDir(), e);
        });
        return d;
    }();
    return dir;
}

/// Writes the input to scratchDir()/name (replacing the last input) and returns the path.
inline fs::path writeInput(std::span<const uint8_t> data, const std::string& name) {
    const fs::path p = scratchDir() / name;
    FILE* f = std::fopen(p.c_str(), "wb");
    if (!f) std::abort();
    if (!data.empty() && std::fwrite(data.data(), 1, data.size(), f) != data.size()) std::abort();
    std::fclose(f);
    return p;
}

/// The most the targets themselves allocate to read a volume: larger volumes are only opened
/// (their header parsed and checked), smaller ones are read to the end in slabs.
inline constexpr uint64_t kReadBytes = uint64_t{16} << 20;
inline constexpr uint64_t kSlabBytes = uint64_t{1} << 20;

/// The options of a windowed input (int16, int32, float, ...: uint8/uint16 pass through and
/// ignore them), chosen by the input's size so that an input always takes the same path: sizes
/// that are multiples of 8 take the default percentile window (two passes and a zero-filled
/// 2^20-bin histogram: some 30 ms an input under the sanitizers, and fuzzing ran 10-fold slower
/// where every windowed input took it), the others --window -1000,1000; bit 3 of the size asks
/// for uint8 output instead of uint16.
/// The options a reader's target opens its input with: `format`, channel 0 (so that colour and
/// multichannel inputs get past the channel check) and, for 4D formats, volume 0 when `volume0`.
inline io::ReaderOptions readerOptions(const std::string& format, bool volume0 = false) {
    io::ReaderOptions o;
    o.format = format;
    o.channels = {0};
    if (volume0) o.volume = 0;
    return o;
}

/// The little-endian unsigned integer of sizeof(T) bytes at p.
template <class T>
T getLE(const uint8_t* p) {
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(p[i]) << (8 * i);
    return T(v);
}

/// The raw reader's options from an input's first kRawHeaderBytes bytes (fuzz/raw.cpp's layout:
/// u32 x, y, z; u8 type, bit 0 uint16; u8 flags, bit 0 big-endian; u16 unused; u64 header bytes).
inline constexpr size_t kRawHeaderBytes = 24;
inline void rawOptions(const uint8_t* p, io::ReaderOptions& o) {
    o.dims = Vec3i{getLE<uint32_t>(p), getLE<uint32_t>(p + 4), getLE<uint32_t>(p + 8)};
    o.type = p[12] & 1 ? SampleType::UInt16 : SampleType::UInt8;
    o.bigEndian = p[13] & 1;
    o.headerBytes = getLE<uint64_t>(p + 16);
}

inline io::ReaderOptions windowFor(io::ReaderOptions o, size_t size) {
    if (size % 8 != 0) o.window = std::array<double, 2>{-1000.0, 1000.0};
    o.type = (size >> 3) & 1 ? SampleType::UInt8 : SampleType::UInt16;
    return o;
}

/// Opens `path` as `options.format` says (the converter's own entry, openVolume) and, when the
/// volume is small, reads all of it as the converter would (increasing z, slab by slab).
inline void openAndRead(const fs::path& path, const io::ReaderOptions& options) {
    expectOnlyInputErrors([&] {
        auto reader = io::openVolume(path, options);
        const io::VolumeInfo& info = reader->info();
        const Vec3i d = info.dims;
        if (d.x <= 0 || d.y <= 0 || d.z <= 0)
            fail<InternalError>(path, "reader accepted dims {}", toString(d));
        // In 128 bits: an unbounded header must not make the target itself wrap.
        const unsigned __int128 slice =
            (unsigned __int128)uint64_t(d.x) * uint64_t(d.y) * sampleBytes(info.sampleType);
        if (slice == 0 || slice * uint64_t(d.z) > kReadBytes) return;
        const int64_t perSlab = std::max<int64_t>(1, int64_t(kSlabBytes / uint64_t(slice)));
        std::vector<std::byte> slab;
        for (int64_t z = 0; z < d.z; z += perSlab) {
            const int64_t n = std::min(perSlab, d.z - z);
            slab.resize(size_t(n) * size_t(slice));
            reader->readSlices(z, n, slab);
        }
    });
}

/// NRRD: true if a header line (before the first blank line) is a 'data file' naming another
/// folder; such inputs are skipped, so that a target never reads files outside its scratch folder.
inline bool namesOtherFolder(std::string_view text) {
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

}  // namespace voxwall::fuzz
