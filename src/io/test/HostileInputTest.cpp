// HostileInputTest.cpp — crafted hostile inputs: dims whose products wrap, sizes out of
// range, headers claiming more than their file can hold, a FIFO in place of a file, windows over
// float64 data near +-1e308, and a DICOM on which GDCM aborts. Each must be a one-line
// voxwall::Error naming the file, at open, before memory is spent on it.
#include <fcntl.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <thread>

#include "HostileFiles.h"
#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

using hostile::Bytes;

void write(const fs::path& p, const Bytes& b) {
    writeBytes(p, b.data(), b.size());
}

ReaderOptions withFormat(const std::string& f) {
    ReaderOptions o;
    o.format = f;
    return o;
}

TEST(HostileInput, Nifti2DimsWhoseProductWrapsAreRefused) {
    TempDir d;
    // 2^32 x 2^32 x 1: the voxel count 2^64 wraps to 0, which an unchecked product passes.
    const fs::path p = d / "wrap.nii";
    write(p, hostile::nifti2({3, int64_t(1) << 32, int64_t(1) << 32, 1, 1, 1, 1, 1}, 2, 8,
                             Bytes(64, 1)));
    expectError<FormatError>([&] { openVolume(p, {}); }, p, "out of range");
    // dim[4] = 2^62 volumes: the count wrapped to 0 and the file converted with exit 0.
    const fs::path q = d / "volumes.nii";
    write(q, hostile::nifti2({4, 4, 4, 4, int64_t(1) << 62, 1, 1, 1}, 2, 8, Bytes(64, 1)));
    expectError<FormatError>([&] { openVolume(q, {}); }, q, "voxels");
    ReaderOptions v;
    v.volume = 0;
    expectError<FormatError>([&] { openVolume(q, v); }, q, "voxels");
}

TEST(HostileInput, NrrdSizesThatWrapOrSaturateAreRefused) {
    TempDir d;
    // A uchar NRRD with these sizes and 64 bytes of data.
    const auto nrrd = [&](const char* name, const std::string& sizes) {
        const fs::path p = d / name;
        writeText(p, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: " + sizes +
                         "\nencoding: raw\n\n" + std::string(64, 'x'));
        return p;
    };
    const fs::path p = nrrd("wrap.nrrd", "4294967296 4294967296 1");
    expectError<FormatError>([&] { openVolume(p, {}); }, p, "4294967296");
    // strtoll saturates to 2^63-1 without ERANGE: the size is refused, not allocated.
    const fs::path q = nrrd("huge.nrrd", "99999999999999999999 2 1");
    expectError<FormatError>([&] { openVolume(q, {}); }, q, "99999999999999999999");
    // Each axis in range, but the product is more than can exist.
    const fs::path r = nrrd("product.nrrd", "2147483647 2147483647 2147483647");
    expectError<FormatError>([&] { openVolume(r, {}); }, r, "voxels");
}

TEST(HostileInput, RawDimsWhoseProductWrapsAndHugeHeaderBytesAreRefused) {
    TempDir d;
    const fs::path empty = d / "empty.raw";
    write(empty, {});
    // 4194304 x 4194304 x 1048576 = 2^64: wrapped to 0 bytes and "matched" the empty file.
    ReaderOptions o;
    o.dims = Vec3i{4194304, 4194304, 1048576};
    expectError<FormatError>([&] { openVolume(empty, o); }, empty, "voxels");
    const fs::path small = d / "small.raw";
    write(small, Bytes(8, 1));
    ReaderOptions h;
    h.dims = Vec3i{2, 2, 2};
    h.headerBytes = std::numeric_limits<uint64_t>::max();
    expectError<FormatError>([&] { openVolume(small, h); }, small, "18446744073709551615");
    h.headerBytes = 0;
    auto r = openVolume(small, h);  // the same file with sane options reads
    EXPECT_EQ(readAll(*r).size(), 8u);
}

TEST(HostileInput, GzipNiftiClaimingMoreThanItCanInflateToFailsAtOpen) {
    TempDir d;
    // 16384 x 16384 x 1 uint8 (256 MiB) in a few hundred bytes: refused before anything is
    // allocated for it, since a gzip file of N bytes inflates to at most 1032 N.
    const fs::path p = d / "bomb.nii.gz";
    write(p, hostile::gzip(hostile::nifti1({3, 16384, 16384, 1, 1, 1, 1, 1}, 2, 8, Bytes(32, 7))));
    EXPECT_LT(fs::file_size(p), 1024u);
    expectError<FormatError>([&] { openVolume(p, {}); }, p, "inflate to at most");
    // A gzipped file that does hold its data still reads.
    const fs::path ok = d / "ok.nii.gz";
    write(ok, hostile::gzip(
                  hostile::nifti1({3, 64, 64, 64, 1, 1, 1, 1}, 2, 8, Bytes(64 * 64 * 64, 3))));
    auto r = openVolume(ok, {});
    const auto all = readAll(*r);
    ASSERT_EQ(all.size(), size_t(64 * 64 * 64));
    EXPECT_EQ(all.back(), std::byte(3));
}

TEST(HostileInput, TiffStripOrTileLargerThanTheFileCanHoldFailsAtOpen) {
    TempDir d;
    // 2147483647 x 1 in 170 bytes: it grew past 13.7 GB with no error.
    const fs::path wide = d / "wide.tif";
    write(wide, hostile::tiff(2147483647u, 1));
    EXPECT_LT(fs::file_size(wide), 200u);
    expectError<FormatError>([&] { openVolume(wide, {}); }, wide, "truncated");
    // A 16 x 16 page in one 65520 x 65520 tile: 4.2 GB for one tile buffer.
    const fs::path tile = d / "tile.tif";
    write(tile, hostile::tiff(16, 16, 65520, 65520));
    expectError<FormatError>([&] { openVolume(tile, {}); }, tile, "tile");
    // The same layouts with their bytes present read.
    const fs::path fine = d / "fine.tif";
    write(fine, hostile::tiff(16, 16, 16, 16, 256));
    auto r = openVolume(fine, {});
    EXPECT_EQ(readAll(*r).size(), 256u);
    const fs::path strip = d / "strip.tif";
    write(strip, hostile::tiff(32, 4, 0, 0, 128));
    EXPECT_EQ(readAll(*openVolume(strip, {})).size(), 128u);
}

// Runs f, which must throw IoError naming `fifo` at once; if it blocks in open(2), a writer is
// opened to release it and the test fails (instead of hanging).
void expectFifoRefused(const fs::path& fifo, const fs::path& input, const ReaderOptions& o) {
    auto result = std::async(std::launch::async, [&]() -> std::string {
        try {
            openVolume(input, o);
            return "no exception";
        } catch (const IoError& e) {
            return e.what();
        } catch (const std::exception& e) {
            return std::string("wrong exception: ") + e.what();
        }
    });
    if (result.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
        ADD_FAILURE() << input << ": blocked opening the FIFO " << fifo;
        const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (fd >= 0) ::close(fd);
    }
    const std::string msg = result.get();
    EXPECT_NE(msg.find(fifo.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("not a regular file"), std::string::npos) << msg;
}

TEST(HostileInput, AFifoInPlaceOfAnInputIsRefusedNotWaitedOn) {
    TempDir d;
    const fs::path fifo = d / "pipe.raw";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    ReaderOptions raw;
    raw.dims = Vec3i{2, 2, 2};
    expectFifoRefused(fifo, fifo, raw);
    for (const char* f : {"", "nifti", "nrrd", "tiff", "png", "dicom"})
        expectFifoRefused(fifo, fifo, withFormat(f));
    // An NRRD whose detached data file is a FIFO.
    const fs::path nhdr = d / "a.nhdr";
    writeText(nhdr,
              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
              "data file: pipe.raw\n");
    expectFifoRefused(fifo, nhdr, {});
    // A NIfTI pair whose .img is a FIFO.
    const fs::path img = d / "pair.img";
    ASSERT_EQ(::mkfifo(img.c_str(), 0600), 0);
    auto hdr = hostile::nifti1({3, 2, 2, 2, 1, 1, 1, 1}, 2, 8, {});
    hdr.resize(348);
    std::memcpy(hdr.data() + 344, "ni1\0", 4);
    hostile::putAt<float>(hdr, 108, 0.0f);
    write(d / "pair.hdr", hdr);
    expectFifoRefused(img, d / "pair.hdr", {});
}

// A float64 NIfTI-2 of 4 x 2 x 1 with the given values (and slope/intercept).
fs::path float64Nifti(const TempDir& d, const std::string& name, const std::vector<double>& v,
                      double slope = 0) {
    Bytes data(v.size() * 8);
    std::memcpy(data.data(), v.data(), data.size());
    const fs::path p = d / name;
    write(p, hostile::nifti2({3, 4, 2, 1, 1, 1, 1, 1}, 64, 64, data, slope, 0));
    return p;
}

TEST(HostileInput, WindowsOverFloat64NearTheLimitsStayFinite) {
    TempDir d;
    const double big = 1e308;
    // hi - lo = 2e308 overflows to inf: the histogram bin was size_t(NaN), undefined behaviour.
    const auto p = float64Nifti(d, "big.nii", {-big, -big, -big / 2, 0, 0, big / 2, big, big});
    auto r = openVolume(p, {});
    ASSERT_TRUE(r->info().mapping.window);
    const auto w = *r->info().mapping.window;
    EXPECT_TRUE(std::isfinite(w[0]) && std::isfinite(w[1]) && w[0] < w[1]) << w[0] << "," << w[1];
    EXPECT_TRUE(std::isfinite(r->info().mapping.slope));
    auto v = readAllAs<uint16_t>(*r);
    EXPECT_EQ(v.front(), 0);
    EXPECT_EQ(v.back(), 65535);
    // An explicit window as wide as the doubles go: ends map to the ends, 0 to the middle.
    ReaderOptions o;
    o.window = std::array<double, 2>{-big, big};
    auto e = openVolume(p, o);
    EXPECT_TRUE(std::isfinite(e->info().mapping.slope));
    v = readAllAs<uint16_t>(*e);
    EXPECT_EQ(v[0], 0);
    EXPECT_EQ(v[3], 32768);
    EXPECT_EQ(v[7], 65535);
    // A constant volume at 1e308: still a non-empty, finite window.
    auto c = openVolume(float64Nifti(d, "const.nii", std::vector<double>(8, big)), {});
    const auto cw = *c->info().mapping.window;
    EXPECT_TRUE(std::isfinite(cw[0]) && std::isfinite(cw[1]) && cw[0] < cw[1]);
    // A slope that takes the values past the doubles: the default window is refused.
    const auto s = float64Nifti(d, "slope.nii", {-big, 0, 0, 0, 0, 0, 0, big}, 1e300);
    expectError<FormatError>([&] { openVolume(s, {}); }, s, "`window`");
}

TEST(HostileInput, GdcmAbortingOnAFileIsAnErrorNamingIt) {
    TempDir d;
    // GDCM asserts on this RT Dose (no Number of Frames) and aborts. GDCM runs in a forked child
    // (a signal there is one line: ForkedCallTest), and the scan refuses this file before GDCM
    // reads its image.
    const fs::path p = d / "dose.dcm";
    write(p, hostile::rtDoseWithoutNumberOfFrames());
    expectError<FormatError>([&] { openVolume(p, {}); }, p, "without Number of Frames");
    // The same in a folder: the message names the file, not only the folder.
    const fs::path dir = d / "series";
    fs::create_directories(dir);
    write(dir / "dose.dcm", hostile::rtDoseWithoutNumberOfFrames());
    expectError<FormatError>([&] { openVolume(dir, withFormat("dicom")); }, dir / "dose.dcm",
                             "an incomplete RT Dose");
}

}  // namespace
}  // namespace voxwall::io::test
