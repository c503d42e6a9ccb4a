// ReaderBenchmarkTest.cpp — not tests: the generator and the timed read behind
// bench/io_readers.sh, disabled unless asked for (--gtest_also_run_disabled_tests).
//
//   VOXWALL_BENCH_DIR=D VOXWALL_BENCH_DIMS=X,Y,Z io_tests --gtest_also_run_disabled_tests
//       --gtest_filter=ReaderBenchmark.DISABLED_Generate       writes every format into D
//   VOXWALL_BENCH_INPUT=P io_tests ... --gtest_filter=ReaderBenchmark.DISABLED_Read
//       reads P through openVolume in 32-slice slabs, prints "RESULT <voxel bytes> <seconds>"
#include <gdcmAttribute.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#include <png.h>
#include <tiffio.h>
#include <zlib.h>

#include <chrono>
#include <cstdio>

#include "TestFiles.h"
#include "voxwall/io/Phantom.h"
#include "voxwall/test/NiftiWrite.h"
#include "voxwall/test/PngWrite.h"

namespace voxwall::io::test {
namespace {

std::string env(const char* name, const char* fallback = "") {
    const char* v = std::getenv(name);
    return v ? v : fallback;
}

void tiffPage(TIFF* t, Vec3i d, const uint16_t* s, uint16_t compression) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(d.x));
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(d.y));
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
    if (compression == COMPRESSION_ADOBE_DEFLATE) TIFFSetField(t, TIFFTAG_ZIPQUALITY, 1);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 32u);
    for (int64_t y = 0; y < d.y; ++y)
        TIFFWriteScanline(t, const_cast<uint16_t*>(s + y * d.x), uint32_t(y), 0);
    TIFFWriteDirectory(t);
}

void pngSlice(const fs::path& p, Vec3i d, const uint16_t* s) {
    voxwall::test::writeGreyPng(p, uint32_t(d.x), uint32_t(d.y), s, /*level=*/1);
}

void dicomSlice(const fs::path& p, Vec3i d, int64_t z, const uint16_t* s) {
    gdcm::ImageWriter w;
    gdcm::Image& im = w.GetImage();
    im.SetNumberOfDimensions(2);
    im.SetDimension(0, unsigned(d.x));
    im.SetDimension(1, unsigned(d.y));
    im.SetPixelFormat(gdcm::PixelFormat(gdcm::PixelFormat::UINT16));
    im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    im.SetOrigin(2, double(z));
    const double cosines[6] = {1, 0, 0, 0, 1, 0};
    im.SetDirectionCosines(cosines);
    gdcm::DataElement px(gdcm::Tag(0x7fe0, 0x0010));
    px.SetByteValue(reinterpret_cast<const char*>(s), uint32_t(d.x * d.y * 2));
    im.SetDataElement(px);
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sop;
    sop.SetValue("1.2.840.10008.5.1.4.1.1.2");
    ds.Replace(sop.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue("1.2.826.0.1.3680043.2.1125.7");
    ds.Replace(series.GetAsDataElement());
    w.SetFileName(p.c_str());
    w.Write();
}

TEST(ReaderBenchmark, DISABLED_Generate) {
    gdcm::Trace::WarningOff();
    const fs::path dir = env("VOXWALL_BENCH_DIR", "/tmp/voxwall-io-bench");
    int64_t x = 512, y = 512, z = 2048;
    std::sscanf(env("VOXWALL_BENCH_DIMS", "512,512,2048").c_str(), "%ld,%ld,%ld", &x, &y, &z);
    const Vec3i d{x, y, z};
    for (const char* sub : {"tiff", "tiff-deflate", "png", "dicom"})
        fs::create_directories(dir / sub);
    auto gen = synthetic(d, SampleType::UInt16, 7);
    std::vector<uint16_t> slice(size_t(d.x * d.y));
    auto bytes = std::as_writable_bytes(std::span(slice));
    FILE* nii = std::fopen((dir / "vol.nii").c_str(), "wb");
    FILE* raw = std::fopen((dir / "vol.raw").c_str(), "wb");
    gzFile gz = gzopen((dir / "vol.nii.gz").c_str(), "wb1");
    const auto h =
        voxwall::test::nifti1File(512, 16, {3, int16_t(d.x), int16_t(d.y), int16_t(d.z), 1});
    std::fwrite(h.data(), 1, h.size(), nii);
    gzwrite(gz, h.data(), unsigned(h.size()));
    TIFF* stack = TIFFOpen((dir / "stack.tif").c_str(), "w8");
    for (int64_t k = 0; k < d.z; ++k) {
        gen->readSlices(k, 1, bytes);
        std::fwrite(slice.data(), 2, slice.size(), nii);
        std::fwrite(slice.data(), 2, slice.size(), raw);
        gzwrite(gz, slice.data(), unsigned(bytes.size()));
        tiffPage(stack, d, slice.data(), COMPRESSION_NONE);
        const std::string n = fmt::format("slice{:05}", k);
        TIFF* t = TIFFOpen((dir / "tiff" / (n + ".tif")).c_str(), "w");
        tiffPage(t, d, slice.data(), COMPRESSION_NONE);
        TIFFClose(t);
        t = TIFFOpen((dir / "tiff-deflate" / (n + ".tif")).c_str(), "w");
        tiffPage(t, d, slice.data(), COMPRESSION_ADOBE_DEFLATE);
        TIFFClose(t);
        pngSlice(dir / "png" / (n + ".png"), d, slice.data());
        dicomSlice(dir / "dicom" / (n + ".dcm"), d, k, slice.data());
    }
    TIFFClose(stack);
    gzclose(gz);
    std::fclose(raw);
    std::fclose(nii);
    writeText(dir / "vol.nhdr",
              fmt::format("NRRD0004\ntype: uint16\ndimension: 3\nsizes: {} {} {}\nendian: little\n"
                          "encoding: raw\nspacings: 1 1 1\ndata file: vol.raw\n",
                          d.x, d.y, d.z));
}

TEST(ReaderBenchmark, DISABLED_Read) {
    const fs::path input = env("VOXWALL_BENCH_INPUT");
    ASSERT_FALSE(input.empty());
    const auto t0 = std::chrono::steady_clock::now();
    auto r = openVolume(input, {});
    const auto& info = r->info();
    const int64_t slab = 32;
    std::vector<std::byte> buf(size_t(slab) * info.sliceBytes());
    uint64_t sum = 0;
    for (int64_t z = 0; z < info.dims.z; z += slab) {
        const int64_t n = std::min(slab, info.dims.z - z);
        r->readSlices(z, n, std::span(buf).first(size_t(n) * info.sliceBytes()));
        sum += uint64_t(buf[0]);  // keep the reads observable
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("RESULT %llu %.3f %llu\n", (unsigned long long)info.totalBytes(), s,
                (unsigned long long)sum);
}

}  // namespace
}  // namespace voxwall::io::test
