// HostileInputCliTest.cpp — `voxwall convert` on crafted hostile inputs: each gives exit 4
// (corrupt input; exit 3 for a FIFO) with one line naming the file, leaves no store, returns at
// once and stays small in memory; a GDCM abort is such an error too, not exit 134.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <limits>

#include "../../io/test/HostileFiles.h"
#include "CliTestUtil.h"

namespace voxwall::test {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& p, const hostile::Bytes& b) {
    writeBytes(p, std::vector<unsigned char>(b.begin(), b.end()));
}

// convert INPUT (with extra options) into a store beside it, under a time limit: exit 124 means
// it hung.
CliResult convert(const CliTempDir& t, const std::string& input, const std::string& extra = "") {
    return runShell("convert '" + input + "' '" + (t / "out.store") + "' --no-progress " + extra,
                    "2>&1");
}

void expectRefused(const CliTempDir& t, const std::string& input, const std::string& extra,
                   int code, const std::string& mention) {
    SCOPED_TRACE(input + " " + extra);
    const auto r = convert(t, input, extra);
    expectOneLineError(r, code, input);
    EXPECT_NE(r.out.find(mention), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(t / "out.store")) << "a failed convert leaves no store";
}

TEST(HostileInputCli, WrappingDimsAndSizesAreExit4NamingTheFile) {
    CliTempDir t;
    write(t / "wrap.nii", hostile::nifti2({3, int64_t(1) << 32, int64_t(1) << 32, 1, 1, 1, 1, 1}, 2,
                                          8, hostile::Bytes(64, 1)));
    expectRefused(t, t / "wrap.nii", "", 4, "out of range");  // was SIGSEGV
    write(t / "volumes.nii",
          hostile::nifti2({4, 4, 4, 4, int64_t(1) << 62, 1, 1, 1}, 2, 8, hostile::Bytes(64, 1)));
    expectRefused(t, t / "volumes.nii", "--volume 0", 4, "voxels");  // was exit 0
    {
        std::ofstream f(t / "wrap.nrrd");
        f << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4294967296 4294967296 1\n"
             "encoding: raw\n\n"
          << std::string(64, 'x');
    }
    expectRefused(t, t / "wrap.nrrd", "", 4, "4294967296");  // was SIGSEGV
    {
        std::ofstream f(t / "huge.nrrd");
        f << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 99999999999999999999 2 1\n"
             "encoding: raw\n\n"
          << std::string(64, 'x');
    }
    expectRefused(t, t / "huge.nrrd", "", 4, "out of range");  // was exit 1, no file
    writeBytes(t / "empty.raw", {});
    expectRefused(t, t / "empty.raw", "--dims 4194304,4194304,1048576 --type uint8", 4,
                  "voxels");  // was SIGSEGV
    writeBytes(t / "small.raw", std::vector<unsigned char>(8, 1));
    expectRefused(t, t / "small.raw", "--dims 2,2,2 --header-bytes 18446744073709551615", 4,
                  "18446744073709551615");  // was exit 3 "Invalid argument"
}

TEST(HostileInputCli, HeadersClaimingMoreThanTheFileHoldsFailFastAndSmall) {
    CliTempDir t;
    write(t / "bomb.nii.gz", hostile::gzip(hostile::nifti1({3, 16384, 16384, 1, 1, 1, 1, 1}, 2, 8,
                                                           hostile::Bytes(32, 7))));
    write(t / "wide.tif", hostile::tiff(2147483647u, 1));
    write(t / "tile.tif", hostile::tiff(16, 16, 65520, 65520));
    // Peak memory (resident, kB) with GNU time where it is installed: a reader that sized its
    // buffers from these headers would take 4.2 GB, 13.7+ GB and 4.2 GB before failing.
    const bool haveTime = fs::exists("/usr/bin/time");
    for (const char* name : {"bomb.nii.gz", "wide.tif", "tile.tif"}) {
        const std::string input = t / name;
        expectRefused(t, input, "", 4, "truncated");
        if (!haveTime) continue;
        const auto r = runShellCommand("/usr/bin/time -f 'PEAK %M' " + std::string(VOXWALL_EXE) +
                                       " convert '" + input + "' '" + (t / "out.store") +
                                       "' --no-progress 2>&1");
        const size_t at = r.out.find("PEAK ");
        ASSERT_NE(at, std::string::npos) << r.out;
        const long kb = std::stol(r.out.substr(at + 5));
        EXPECT_LT(kb, 200 * 1024) << name << " peaked at " << kb << " kB";
    }
}

TEST(HostileInputCli, ASliceLargerThanMemoryAllowsIsExit4NamingTheFile) {
    CliTempDir t;
    // A valid 100000 x 100000 TIFF (10 GB of zeros in ~100 KB: its strips share one blob). The
    // converter holds whole slices; under an 8 GB address-space limit this was exit 5 "out of
    // memory" naming nothing.
    write(t / "big.tif", hostile::sharedStripTiff(100000, 100000, 1000));
    EXPECT_LT(fs::file_size(t / "big.tif"), 1u << 20);
    const auto r =
        runShellCommand("ulimit -v 8000000; " + std::string(VOXWALL_EXE) + " convert '" +
                        (t / "big.tif") + "' '" + (t / "out.store") + "' --no-progress 2>&1");
    expectOneLineError(CliResult{r.exitCode, r.out, ""}, 4, t / "big.tif");
    EXPECT_NE(r.out.find("100000x100000 uint8"), std::string::npos) << r.out;
}

TEST(HostileInputCli, AFifoInputIsExit3AtOnce) {
    CliTempDir t;
    ASSERT_EQ(::mkfifo((t / "pipe.raw").c_str(), 0600), 0);
    // `timeout`: a hang in open(2) shows as exit 124 instead of a stuck test.
    auto r =
        runShellCommand("timeout 30 " + std::string(VOXWALL_EXE) + " convert '" + (t / "pipe.raw") +
                        "' '" + (t / "out.store") + "' --dims 2,2,2 --no-progress 2>&1");
    EXPECT_EQ(r.exitCode, 3) << r.out;
    EXPECT_NE(r.out.find("pipe.raw: not a regular file"), std::string::npos) << r.out;
    {
        std::ofstream f(t / "a.nhdr");
        f << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "data file: pipe.raw\n";
    }
    r = runShellCommand("timeout 30 " + std::string(VOXWALL_EXE) + " convert '" + (t / "a.nhdr") +
                        "' '" + (t / "out.store") + "' --no-progress 2>&1");
    EXPECT_EQ(r.exitCode, 3) << r.out;
    EXPECT_NE(r.out.find("pipe.raw: not a regular file"), std::string::npos) << r.out;
}

TEST(HostileInputCli, AGdcmAbortIsExit4NamingTheFile) {
    CliTempDir t;
    // An RT Dose without Number of Frames: GDCM asserts and aborts reading its image (exit 134,
    // the assertion on stderr); the scan refuses it before GDCM reads the image.
    write(t / "dose.dcm", hostile::rtDoseWithoutNumberOfFrames());
    expectRefused(t, t / "dose.dcm", "", 4, "without Number of Frames");
    fs::create_directories(t / "series");
    write(t / "series/dose.dcm", hostile::rtDoseWithoutNumberOfFrames());
    expectRefused(t, t / "series", "", 4, "series/dose.dcm");
}

}  // namespace
}  // namespace voxwall::test
