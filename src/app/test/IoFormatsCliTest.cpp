// IoFormatsCliTest.cpp — `voxwall convert` on every input format: the real MRI head through a
// TIFF stack, a multi-page TIFF and a PNG folder gives the same store content as the NIfTI; each
// input error gives a non-zero exit and one line naming the file, and leaves no store.
#include <gtest/gtest.h>
#include <png.h>
#include <tiffio.h>
#include <zlib.h>

#include <cstring>

#include "CliTestUtil.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/test/NiftiWrite.h"
#include "voxwall/test/PngWrite.h"
#include "voxwall/test/TiffPatch.h"
#include "voxwall/test/TiffWrite.h"

namespace voxwall::test {
namespace {

namespace fs = std::filesystem;

struct Head {
    Vec3i dims;
    std::vector<unsigned char> voxels;
};

const Head& mriHead() {
    static const Head head = [] {
        Head h;
        auto r = io::openVolume(VOXWALL_MRI_HEAD, {});
        h.dims = r->info().dims;
        h.voxels.resize(r->info().totalBytes());
        r->readSlices(0, h.dims.z, std::as_writable_bytes(std::span(h.voxels)));
        return h;
    }();
    return head;
}

void writeTiffPage(TIFF* t, const Head& h, int64_t z, uint16_t compression) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(h.dims.x));
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(h.dims.y));
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 8);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 16u);
    const size_t slice = size_t(h.dims.x * h.dims.y);
    for (int64_t y = 0; y < h.dims.y; ++y)
        TIFFWriteScanline(
            t,
            const_cast<unsigned char*>(h.voxels.data() + size_t(z) * slice + size_t(y * h.dims.x)),
            uint32_t(y), 0);
    TIFFWriteDirectory(t);
}

void writePng(const fs::path& p, const Head& h, int64_t z) {
    writeGreyPng(p, uint32_t(h.dims.x), uint32_t(h.dims.y),
                 h.voxels.data() + size_t(z) * size_t(h.dims.x * h.dims.y));
}

std::vector<unsigned char> convertAndExtract(const CliTempDir& dir, const std::string& input,
                                             const std::string& name,
                                             const std::string& extra = "") {
    const std::string store = dir / ("store-" + name);
    const auto c =
        runVoxwall("convert '" + input + "' '" + store + "' --no-progress --threads 2 " + extra);
    EXPECT_EQ(c.exitCode, 0) << c.out;
    const std::string out = dir / (name + ".raw");
    const auto e = runVoxwall("extract '" + store + "' '" + out + "' --level 0");
    EXPECT_EQ(e.exitCode, 0) << e.out;
    return readBytes(out);
}

TEST(IoFormatsCli, MriHeadThroughTiffStackAndPngFolderGivesTheSameStore) {
    if (!fs::exists(VOXWALL_MRI_HEAD)) GTEST_SKIP() << "mricron-data not installed";
    const Head& h = mriHead();
    CliTempDir dir;
    fs::create_directories(dir.path / "tif");
    fs::create_directories(dir.path / "png");
    TIFF* multi = TIFFOpen((dir / "head.tif").c_str(), "w8");  // BigTIFF, LZW
    for (int64_t z = 0; z < h.dims.z; ++z) {
        // Unpadded numbers: the natural sort must put slice2 before slice10.
        TIFF* t = TIFFOpen((dir.path / "tif" / fmt::format("slice{}.tif", z)).c_str(), "w");
        writeTiffPage(t, h, z, COMPRESSION_ADOBE_DEFLATE);
        TIFFClose(t);
        writeTiffPage(multi, h, z, COMPRESSION_LZW);
        writePng(dir.path / "png" / fmt::format("head_{}.png", z), h, z);
    }
    TIFFClose(multi);
    const auto fromNifti = convertAndExtract(dir, VOXWALL_MRI_HEAD, "nii");
    ASSERT_EQ(fromNifti, h.voxels);
    EXPECT_EQ(convertAndExtract(dir, dir / "tif", "tif"), fromNifti);
    EXPECT_EQ(convertAndExtract(dir, dir / "head.tif", "multi"), fromNifti);
    EXPECT_EQ(convertAndExtract(dir, dir / "png", "png"), fromNifti);
    // The brick files are the same bytes too (the store content, not only its decoding).
    for (const char* other : {"tif", "multi", "png"})
        for (const auto& e : fs::recursive_directory_iterator(dir.path / "store-nii")) {
            if (!e.is_regular_file() || e.path().filename() == "manifest.json") continue;
            const fs::path rel = fs::relative(e.path(), dir.path / "store-nii");
            EXPECT_EQ(readBytes(e.path()),
                      readBytes(dir.path / ("store-" + std::string(other)) / rel))
                << other << " " << rel;
        }
}

// One line on stderr naming the file, a non-zero exit, and no store.
void expectCliError(const CliTempDir& dir, const std::string& input, const std::string& names,
                    const std::string& extra = "", const std::string& mentions = "") {
    const std::string store = dir / "bad-store";
    const auto r = runVoxwall("convert '" + input + "' '" + store + "' --no-progress " + extra);
    EXPECT_NE(r.exitCode, 0) << input;
    EXPECT_NE(r.exitCode, 1) << "an internal error, not an input error: " << r.out;
    EXPECT_EQ(r.lines(), 1) << r.out;
    EXPECT_NE(r.out.find(names), std::string::npos) << r.out;
    if (!mentions.empty()) {
        EXPECT_NE(r.out.find(mentions), std::string::npos) << r.out;
    }
    EXPECT_FALSE(fs::exists(store)) << r.out;
}

/// One 8-bit page of w x hgt, every sample 7.
void writeGray(const fs::path& p, int w, int hgt, int spp = 1) {
    writeTiff8(p, {w, hgt, 1, spp}, [](int, int, int, int) { return uint8_t(7); });
}

TEST(IoFormatsCli, InputErrorsAreOneLineNamingTheFile) {
    CliTempDir dir;
    // Slices of different size.
    fs::create_directories(dir.path / "sizes");
    writeGray(dir.path / "sizes" / "s1.tif", 8, 8);
    writeGray(dir.path / "sizes" / "s2.tif", 8, 9);
    expectCliError(dir, dir / "sizes", "s2.tif");
    // A missing slice in a numbered sequence.
    fs::create_directories(dir.path / "gap");
    for (int i : {1, 2, 3, 5}) writeGray(dir.path / "gap" / fmt::format("z{}.tif", i), 4, 4);
    expectCliError(dir, dir / "gap", "z4.tif", "", "missing slice");
    // An empty folder.
    fs::create_directories(dir.path / "empty");
    expectCliError(dir, dir / "empty", "empty", "", "empty folder");
    // RGB: every channel by default, one with --channel; a channel it lacks is an error.
    fs::create_directories(dir.path / "rgb");
    writeGray(dir.path / "rgb" / "c.tif", 4, 4, 3);
    expectCliError(dir, dir / "rgb/c.tif", "c.tif", "--channel 3", "--channel");
    EXPECT_EQ(runVoxwall("convert '" + dir / "rgb/c.tif" + "' '" + dir / "rgb-store" +
                         "' --channel 1 --no-progress")
                  .exitCode,
              0);
    // 4D NIfTI without --volume; with it, fine.
    writeBytes(dir.path / "t.nii", nifti1File(2, 8, {4, 2, 2, 2, 3}, 24));
    expectCliError(dir, dir / "t.nii", "t.nii", "", "--volume");
    EXPECT_EQ(runVoxwall("convert '" + dir / "t.nii" + "' '" + dir / "t-store" +
                         "' --volume 2 --no-progress")
                  .exitCode,
              0);
    // A truncated NIfTI, plain and gzipped (the latter found while converting).
    auto full = nifti1File(512, 16, {3, 16, 16, 16, 1}, 16 * 16 * 16 * 2);
    for (size_t i = 352; i < full.size(); ++i) full[i] = (unsigned char)(i * 13);
    writeBytes(dir.path / "cut.nii", std::vector<unsigned char>(full.begin(), full.end() - 100));
    expectCliError(dir, dir / "cut.nii", "cut.nii", "", "truncated");
    gzFile gz = gzopen((dir / "cut.nii.gz").c_str(), "wb");
    gzwrite(gz, full.data(), unsigned(full.size() - 100));
    gzclose(gz);
    expectCliError(dir, dir / "cut.nii.gz", "cut.nii.gz", "", "truncated");
    // Unsupported datatype and a corrupt header.
    writeBytes(dir.path / "cplx.nii", nifti1File(32, 64, {3, 2, 2, 2, 1}, 64));
    expectCliError(dir, dir / "cplx.nii", "cplx.nii", "", "datatype");
    writeBytes(dir.path / "junk.nii", std::vector<unsigned char>(400, 'j'));
    expectCliError(dir, dir / "junk.nii", "junk.nii");
    // Unsupported TIFF compression (an unknown scheme id patched into the directory).
    writeGray(dir.path / "unk.tif", 4, 4);
    auto b = readBytes(dir.path / "unk.tif");
    setTiffShortTag(b.data(), 259, 60000);
    writeBytes(dir.path / "unk.tif", b);
    expectCliError(dir, dir / "unk.tif", "unk.tif", "", "compression");
    // A NRRD whose sizes disagree with its data.
    std::string nrrd = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n" +
                       std::string(100, 'x');
    writeBytes(dir.path / "short.nrrd", std::vector<unsigned char>(nrrd.begin(), nrrd.end()));
    expectCliError(dir, dir / "short.nrrd", "short.nrrd", "", "truncated");
}

TEST(IoFormatsCli, Int16WindowIsRecordedAndExactAtTheEnds) {
    CliTempDir dir;
    auto h = nifti1File(4, 16, {3, 4, 1, 1, 1}, 8);
    const int16_t v[4] = {-500, -100, 300, 900};
    std::memcpy(h.data() + 352, v, 8);
    writeBytes(dir.path / "ct.nii", h);
    const auto out = convertAndExtract(dir, dir / "ct.nii", "ct", "--window -100,300 --type uint8");
    EXPECT_EQ(out, (std::vector<unsigned char>{0, 0, 255, 255}));
    const auto info = runVoxwall("info '" + dir / "store-ct" + "' --json");
    EXPECT_NE(info.out.find("int16"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find("-100"), std::string::npos) << info.out;
}

}  // namespace
}  // namespace voxwall::test
