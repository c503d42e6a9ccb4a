// fuzz/convert.cpp — end to end: an input file converted into a store (src/store Converter), the
// store opened again (VolumeStore) and every level read back. The input's first byte picks the
// format (0: NIfTI, 1: NRRD, 2: TIFF, 3: PNG, 4: raw with fuzz/raw.cpp's 24-byte options; the
// value modulo 5), the rest is the file.
//
// What the reader targets cannot see: the converter's own allocations (two slabs of brick
// layers, made from the header's dims before the data is shown to exist: a memory bomb here
// shows as a libFuzzer out-of-memory), and the round trip: a lossless store's level 0 must be
// the input, sample for sample (checked when the volume is small; a difference aborts).
#include <cstring>

#include "FuzzSupport.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
namespace fs = std::filesystem;

namespace {

// The whole volume as the reader gives it, or empty when it is larger than kReadBytes.
std::vector<std::byte> readAll(io::VolumeReader& reader) {
    const Vec3i d = reader.info().dims;
    const unsigned __int128 slice =
        (unsigned __int128)uint64_t(d.x) * uint64_t(d.y) * sampleBytes(reader.info().sampleType);
    if (slice == 0 || slice * uint64_t(d.z) > fuzz::kReadBytes) return {};
    std::vector<std::byte> all(size_t(slice) * size_t(d.z));
    reader.readSlices(0, d.z, all);
    return all;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const char* const kFormats[] = {"nifti", "nrrd", "tiff", "png", "raw"};
    static const char* const kNames[] = {"input.nii", "input.nrrd", "input.tif", "input.png",
                                         "input.raw"};
    static const bool once = [] {  // a detached NRRD header's data file (fuzz/nrrd.cpp)
        std::vector<uint8_t> raw(4096);
        for (size_t i = 0; i < raw.size(); ++i) raw[i] = uint8_t(i * 7);
        fuzz::writeInput(raw, "data.raw");
        return true;
    }();
    (void)once;
    const int f = data[0] % 5;
    io::ReaderOptions options = fuzz::windowFor({}, size);
    options.format = kFormats[f];
    options.volume = f <= 1 ? std::optional<int>(0) : std::nullopt;
    options.channels = {0};
    const uint8_t* file = data + 1;
    size_t fileSize = size - 1;
    if (f == 4) {
        if (fileSize < fuzz::kRawHeaderBytes) return 0;
        fuzz::rawOptions(file, options);
        file += fuzz::kRawHeaderBytes;
        fileSize -= fuzz::kRawHeaderBytes;
    }
    // NRRD: no 'data file' outside the scratch folder (skipped, as in fuzz/nrrd.cpp).
    if (f == 1 && fuzz::namesOtherFolder({reinterpret_cast<const char*>(file), fileSize})) return 0;
    const fs::path input = fuzz::writeInput({file, fileSize}, kNames[f]);
    const fs::path store = fuzz::scratchDir() / "converted";
    std::error_code ec;
    fs::remove_all(store, ec);

    fuzz::expectOnlyInputErrors([&] {
        store::ConvertOptions co;
        co.levels = 2;
        co.threads = 1;
        co.quiet = true;
        {
            auto reader = io::openVolume(input, options);
            store::convertVolume(*reader, store, co);
        }
        const std::vector<std::byte> original = [&] {
            auto again = io::openVolume(input, options);
            return readAll(*again);
        }();
        const store::VolumeStore vs(store);
        for (int level = vs.manifest().levels; level >= 0; --level) {
            const store::LevelVolume v = vs.readLevel(level, nullptr, 1);
            if (level == 0 && !original.empty() &&
                (v.data.size() != original.size() ||
                 std::memcmp(v.data.data(), original.data(), original.size()) != 0))
                fail<InternalError>(input, "level 0 of the lossless store differs from the input");
        }
    });
    return 0;
}
