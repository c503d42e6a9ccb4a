// MutatedInputTest.cpp — valid small files of every format with random bytes changed or cut:
// each must read to its end or fail with a voxwall::Error, never crash or throw anything else,
// and none may claim more than its file can hold. (app/test MutatedConvertTest converts them.)
#include "MutationSeeds.h"
#include "TestFiles.h"
#include "voxwall/io/ReadLimits.h"

namespace voxwall::io::test {
namespace {

void mutateAndRead(const TempDir& dir, const std::string& name, const std::vector<std::byte>& seed,
                   const std::string& format, std::mt19937& rng,
                   int iterations = mutation::mutationCount()) {
    ASSERT_FALSE(seed.empty()) << name;
    ReaderOptions o;
    o.format = format;
    int ok = 0, failed = 0;
    for (int iter = 0; iter < iterations; ++iter) {
        const auto b = mutation::mutant(seed, iter, rng);
        const fs::path p = dir / fmt::format("{}-{}", iter, name);
        writeBytes(p, b.data(), b.size());
        if (std::getenv("VOXWALL_MUTATIONS_TRACE")) std::fprintf(stderr, "TRY %s\n", p.c_str());
        try {
            auto r = openVolume(p, o);
            // Whatever its header claims, an opened file holds (or, compressed, can inflate to)
            // its volume: every mutant that opens is read to its end, none skipped for its size.
            // (Stored samples are at most twice the file's: int8 is windowed to uint16.)
            const uint64_t holds = std::max<uint64_t>(64u << 20, 2 * maxInflated(b.size()));
            EXPECT_LE(r->info().totalBytes(), holds)
                << p << " claims " << toString(r->info().dims) << " in " << b.size() << " bytes";
            if (r->info().totalBytes() <= holds) readAll(*r);
            ++ok;
        } catch (const InternalError& e) {
            ADD_FAILURE() << "internal error on " << p << ": " << e.what();
        } catch (const Error& e) {
            ++failed;
        } catch (const std::exception& e) {
            ADD_FAILURE() << "non-voxwall exception on " << p << ": " << e.what();
        }
        fs::remove(p);
    }
    EXPECT_GT(failed, 0) << name;  // the mutations are not all harmless
}

TEST(MutatedInput, EveryFormatFailsCleanly) {
    TempDir dir;
    std::mt19937 rng(12345);
    using namespace mutation;
    mutateAndRead(dir, "a.nii", niftiFile(), "", rng);
    mutateAndRead(dir, "a.nii.gz", gzipped(niftiFile()), "nifti", rng);
    mutateAndRead(dir, "a.nrrd", nrrdFile(), "nrrd", rng);
    mutateAndRead(dir, "s.tif", tiffFile(dir.path(), false, COMPRESSION_LZW), "tiff", rng);
    mutateAndRead(dir, "t.tif", tiffFile(dir.path(), true, COMPRESSION_ADOBE_DEFLATE), "tiff", rng);
    mutateAndRead(dir, "u.tif", tiffFile(dir.path(), false, COMPRESSION_NONE), "tiff", rng);
    mutateAndRead(dir, "a.png", pngFile(dir.path()), "png", rng);
    mutateAndRead(dir, "a.dcm", dicomFile(dir.path()), "dicom", rng);
    // DICOM as other writers encode it: implicit VR, big endian, encapsulated (RLE,
    // JPEG-LS with Bits Stored 12), a multi-frame RT Dose; a quarter of the mutants each (each
    // mutant costs two GDCM forks), VOXWALL_MUTATIONS=N for more.
    const int some = std::max(10, mutationCount() / 4);
    using TS = gdcm::TransferSyntax;
    mutateAndRead(dir, "i.dcm", dicomFile(dir.path(), TS::ImplicitVRLittleEndian), "dicom", rng,
                  some);
    mutateAndRead(dir, "b.dcm", dicomFile(dir.path(), TS::ExplicitVRBigEndian), "dicom", rng, some);
    mutateAndRead(dir, "r.dcm", dicomFile(dir.path(), TS::RLELossless), "dicom", rng, some);
    mutateAndRead(dir, "j.dcm", dicomFile(dir.path(), TS::JPEGLSLossless, 12), "dicom", rng, some);
    mutateAndRead(dir, "m.dcm", multiFrameDicomFile(), "dicom", rng, some);
}

}  // namespace
}  // namespace voxwall::io::test
