// MutatedConvertTest.cpp — the io mutation seeds (every format, bytes changed or cut) converted
// into a store: every mutant that opens converts, whatever size its header claims, or fails with
// a voxwall::Error; none crashes, throws anything else, or fails an internal check.
#include <gtest/gtest.h>

#include "../../io/test/MutationSeeds.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/store/Converter.h"
#include "voxwall/test/TempDir.h"

namespace voxwall::test {
namespace {

namespace fs = std::filesystem;

void writeFile(const fs::path& p, const std::vector<std::byte>& b) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// Returns how many mutants converted.
int mutateAndConvert(const TempDir& dir, const std::string& name,
                     const std::vector<std::byte>& seed, const std::string& format,
                     std::mt19937& rng, int iterations = mutation::mutationCount()) {
    EXPECT_FALSE(seed.empty()) << name;
    if (seed.empty()) return 0;
    io::ReaderOptions o;
    o.format = format;
    store::ConvertOptions opt;
    opt.threads = 2;
    opt.quiet = true;
    opt.force = true;
    int converted = 0, failed = 0;
    for (int iter = 0; iter < iterations; ++iter) {
        const auto b = mutation::mutant(seed, iter, rng);
        const fs::path p = dir.path / fmt::format("{}-{}", iter, name);
        writeFile(p, b);
        const fs::path out = dir.path / fmt::format("{}-{}.store", iter, name);
        try {
            auto r = io::openVolume(p, o);
            const auto m = store::convertVolume(*r, out, opt);
            EXPECT_EQ(m.dims, r->info().dims) << p;
            ++converted;
        } catch (const InternalError& e) {
            ADD_FAILURE() << "internal error on " << p << ": " << e.what();
        } catch (const Error& e) {
            ++failed;
            const std::string msg = e.what();
            EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
        } catch (const std::exception& e) {
            ADD_FAILURE() << "non-voxwall exception on " << p << ": " << e.what();
        }
        fs::remove(p);
        std::error_code ec;
        fs::remove_all(out, ec);
    }
    EXPECT_GT(failed, 0) << name;  // the mutations are not all harmless
    return converted;
}

TEST(MutatedConvert, EveryFormatConvertsOrFailsCleanly) {
    TempDir dir;
    std::mt19937 rng(54321);
    using namespace mutation;
    // Uncompressed formats: many mutants still open and reach the converter. (Compressed ones
    // mostly fail their checksums first: those only need to fail cleanly.)
    EXPECT_GT(mutateAndConvert(dir, "a.nii", niftiFile(), "", rng), 0);
    mutateAndConvert(dir, "a.nii.gz", gzipped(niftiFile()), "nifti", rng);
    EXPECT_GT(mutateAndConvert(dir, "a.nrrd", nrrdFile(), "nrrd", rng), 0);
    mutateAndConvert(dir, "s.tif", tiffFile(dir.path, false, COMPRESSION_LZW), "tiff", rng);
    mutateAndConvert(dir, "t.tif", tiffFile(dir.path, true, COMPRESSION_ADOBE_DEFLATE), "tiff",
                     rng);
    EXPECT_GT(
        mutateAndConvert(dir, "u.tif", tiffFile(dir.path, false, COMPRESSION_NONE), "tiff", rng),
        0);
    mutateAndConvert(dir, "a.png", pngFile(dir.path), "png", rng);
    EXPECT_GT(mutateAndConvert(dir, "a.dcm", dicomFile(dir.path), "dicom", rng), 0);
    // DICOM as other writers encode it: implicit VR, big endian and a multi-frame RT
    // Dose open and convert; encapsulated (JPEG-LS, 12 of 16 bits) only fails cleanly. A quarter
    // of the mutants each (two GDCM forks per mutant).
    const int some = std::max(10, mutationCount() / 4);
    using TS = gdcm::TransferSyntax;
    EXPECT_GT(mutateAndConvert(dir, "i.dcm", dicomFile(dir.path, TS::ImplicitVRLittleEndian),
                               "dicom", rng, some),
              0);
    EXPECT_GT(mutateAndConvert(dir, "b.dcm", dicomFile(dir.path, TS::ExplicitVRBigEndian), "dicom",
                               rng, some),
              0);
    EXPECT_GT(mutateAndConvert(dir, "m.dcm", multiFrameDicomFile(), "dicom", rng, some), 0);
    mutateAndConvert(dir, "j.dcm", dicomFile(dir.path, TS::JPEGLSLossless, 12), "dicom", rng, some);
}

}  // namespace
}  // namespace voxwall::test
