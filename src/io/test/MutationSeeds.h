// MutationSeeds.h — valid small files of every format, the seeds the mutation tests change
// (MutatedInputTest reads the mutants; app/test MutatedConvertTest converts them).
#pragma once

#include <gdcmAttribute.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#include <png.h>
#include <tiffio.h>
#include <zlib.h>

#include "HostileFiles.h"
#include "voxwall/test/FileBytes.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace voxwall::mutation {

namespace fs = std::filesystem;

using voxwall::test::readFileBytes;

inline std::vector<std::byte> niftiFile() {
    std::vector<std::byte> h(352 + 6 * 5 * 4 * 2, std::byte(0));
    const int32_t size = 348;
    std::memcpy(h.data(), &size, 4);
    const int16_t dim[8] = {3, 6, 5, 4, 1, 1, 1, 1}, type = 4, bits = 16;
    std::memcpy(h.data() + 40, dim, 16);
    std::memcpy(h.data() + 70, &type, 2);
    std::memcpy(h.data() + 72, &bits, 2);
    const float pix[8] = {1, 1, 1, 1, 1, 1, 1, 1}, off = 352, slope = 1.5f;
    std::memcpy(h.data() + 76, pix, 32);
    std::memcpy(h.data() + 108, &off, 4);
    std::memcpy(h.data() + 112, &slope, 4);
    std::memcpy(h.data() + 344, "n+1", 4);
    for (size_t i = 352; i < h.size(); ++i) h[i] = std::byte(i * 31);
    return h;
}

inline std::vector<std::byte> nrrdFile() {
    std::string s =
        "NRRD0004\ntype: short\ndimension: 3\nsizes: 6 5 4\nendian: big\nencoding: raw\n"
        "space directions: (1,0,0) (0,2,0) (0,0,3)\n\n";
    s += std::string(240, '\x11');
    std::vector<std::byte> b(s.size());
    std::memcpy(b.data(), s.data(), s.size());
    return b;
}

inline std::vector<std::byte> tiffFile(const fs::path& dir, bool tiled, uint16_t compression) {
    const fs::path p = dir / "seed.tif";
    TIFF* t = TIFFOpen(p.c_str(), "w");
    for (int page = 0; page < 3; ++page) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 20u);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, 18u);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
        std::vector<uint16_t> buf(16 * 16);
        for (size_t i = 0; i < buf.size(); ++i) buf[i] = uint16_t(i * 977 + size_t(page));
        if (tiled) {
            TIFFSetField(t, TIFFTAG_TILEWIDTH, 16u);
            TIFFSetField(t, TIFFTAG_TILELENGTH, 16u);
            for (uint32_t y = 0; y < 18; y += 16)
                for (uint32_t x = 0; x < 20; x += 16) TIFFWriteTile(t, buf.data(), x, y, 0, 0);
        } else {
            TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 4u);
            for (uint32_t y = 0; y < 18; ++y) TIFFWriteScanline(t, buf.data(), y, 0);
        }
        TIFFWriteDirectory(t);
    }
    TIFFClose(t);
    return readFileBytes(p);
}

inline std::vector<std::byte> pngFile(const fs::path& dir) {
    const fs::path p = dir / "seed.png";
    FILE* fp = std::fopen(p.c_str(), "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) return {};
    png_init_io(png, fp);
    png_set_IHDR(png, info, 17, 9, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    std::vector<uint8_t> row(34);
    for (int y = 0; y < 9; ++y) {
        for (size_t i = 0; i < row.size(); ++i) row[i] = uint8_t(i * 7 + size_t(y));
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
    return readFileBytes(p);
}

/// A small CT image (int16, 8x6) in transfer syntax `ts` (default explicit VR little endian;
/// implicit VR, explicit big endian, and encapsulated ones via GDCM's transcoder) with Bits Stored
/// `bitsStored`.
inline std::vector<std::byte> dicomFile(
    const fs::path& dir,
    gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::ExplicitVRLittleEndian,
    unsigned short bitsStored = 16) {
    gdcm::Trace::WarningOff();
    const fs::path p =
        dir / ("seed-" + std::to_string(int(ts)) + "-" + std::to_string(bitsStored) + ".dcm");
    gdcm::ImageWriter w;
    gdcm::Image& im = w.GetImage();
    im.SetNumberOfDimensions(2);
    im.SetDimension(0, 8);
    im.SetDimension(1, 6);
    im.SetPixelFormat(gdcm::PixelFormat(1, 16, bitsStored, bitsStored - 1, 1));
    im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    im.SetIntercept(-1024);
    std::vector<int16_t> px(48);
    for (size_t i = 0; i < px.size(); ++i) px[i] = int16_t(int(i % 97) * 40 - 900);
    gdcm::DataElement pd(gdcm::Tag(0x7fe0, 0x0010));
    pd.SetByteValue(reinterpret_cast<const char*>(px.data()), uint32_t(px.size() * 2));
    im.SetDataElement(pd);
    gdcm::Attribute<0x0008, 0x0016> sop;
    sop.SetValue("1.2.840.10008.5.1.4.1.1.2");
    w.GetFile().GetDataSet().Replace(sop.GetAsDataElement());
    if (ts != gdcm::TransferSyntax::ExplicitVRLittleEndian) {
        gdcm::ImageChangeTransferSyntax change;
        change.SetTransferSyntax(ts);
        change.SetInput(im);
        if (!change.Change()) return {};
        w.SetImage(change.GetOutput());
    }
    w.SetFileName(p.c_str());
    if (!w.Write()) return {};
    return readFileBytes(p);
}

/// A multi-frame RT Dose (2 frames of 4x4, Grid Frame Offset Vector; HostileFiles.h's file with
/// its Number of Frames).
inline std::vector<std::byte> multiFrameDicomFile() {
    const auto b = hostile::rtDoseWithoutNumberOfFrames(true);
    std::vector<std::byte> out(b.size());
    std::memcpy(out.data(), b.data(), b.size());
    return out;
}

inline std::vector<std::byte> gzipped(const std::vector<std::byte>& in) {
    std::vector<std::byte> out(compressBound(uLong(in.size())) + 64);
    z_stream z{};
    deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
    z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
    z.avail_in = uInt(in.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = uInt(out.size());
    deflate(&z, Z_FINISH);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

/// One mutant of `seed`: iteration `iter` cuts it (every third) or changes 1 or 8 random bytes.
inline std::vector<std::byte> mutant(const std::vector<std::byte>& seed, int iter,
                                     std::mt19937& rng) {
    auto b = seed;
    const int kind = iter % 3;
    if (kind == 2) {
        b.resize(std::uniform_int_distribution<size_t>(0, b.size() - 1)(rng));
    } else {
        const int n = kind == 0 ? 1 : 8;
        for (int k = 0; k < n; ++k)
            b[std::uniform_int_distribution<size_t>(0, b.size() - 1)(rng)] =
                std::byte(std::uniform_int_distribution<int>(0, 255)(rng));
    }
    return b;
}

/// VOXWALL_MUTATIONS raises the count for a longer hunt (e.g. under ASan); 40 by default.
inline int mutationCount() {
    const char* env = std::getenv("VOXWALL_MUTATIONS");
    return env ? std::atoi(env) : 40;
}

}  // namespace voxwall::mutation
