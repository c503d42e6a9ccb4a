// voxwall/test/TiffWrite.h — writing an 8-bit TIFF stack with libtiff: grey or several samples
// per pixel, chunky or planar, with an image description and a resolution where asked (test
// support, header-only; the test binary links libtiff).
#pragma once

#include <algorithm>

#include <tiffio.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxwall::test {

struct TiffSpec {
    int width = 1, height = 1, pages = 1;
    int samplesPerPixel = 1;         ///< 3 or more: RGB; 4: the fourth is alpha (unassociated)
    bool planar = false;             ///< PLANARCONFIG_SEPARATE: one plane a sample
    int rowsPerStrip = 0;            ///< 0: one strip a page
    float resolution = 0;            ///< > 0: the X and Y resolution; < 0: a stated 0
    std::string description{};       ///< ImageDescription, unless empty
    bool describeEveryPage = false;  ///< else the first page only
};

/// Writes the TIFF `s` describes to p, sample c of pixel (x, y) of page z being
/// sample(c, x, y, z); std::runtime_error naming the file where libtiff fails.
template <class Sample>
void writeTiff8(const std::filesystem::path& p, const TiffSpec& s, Sample sample) {
    const auto fail = [&](const char* what) { throw std::runtime_error(p.string() + ": " + what); };
    TIFF* t = TIFFOpen(p.c_str(), "w");
    if (!t) fail("cannot be written");
    const int spp = s.samplesPerPixel;
    for (int z = 0; z < s.pages; ++z) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(s.width));
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(s.height));
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, uint16_t(8));
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, uint16_t(spp));
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
        if (spp == 4) {
            const uint16_t extra = EXTRASAMPLE_UNASSALPHA;
            TIFFSetField(t, TIFFTAG_EXTRASAMPLES, uint16_t(1), &extra);
        }
        TIFFSetField(t, TIFFTAG_PLANARCONFIG,
                     s.planar ? PLANARCONFIG_SEPARATE : PLANARCONFIG_CONTIG);
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP,
                     uint32_t(s.rowsPerStrip > 0 ? s.rowsPerStrip : s.height));
        if (s.resolution != 0) {
            TIFFSetField(t, TIFFTAG_XRESOLUTION, std::max(s.resolution, 0.0f));
            TIFFSetField(t, TIFFTAG_YRESOLUTION, std::max(s.resolution, 0.0f));
        }
        if (!s.description.empty() && (z == 0 || s.describeEveryPage))
            TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, s.description.c_str());
        std::vector<uint8_t> row(size_t(s.width) * size_t(spp));
        for (int plane = 0; plane < (s.planar ? spp : 1); ++plane)
            for (int y = 0; y < s.height; ++y) {
                for (int x = 0; x < s.width; ++x)
                    if (s.planar)
                        row[size_t(x)] = sample(plane, x, y, z);
                    else
                        for (int c = 0; c < spp; ++c)
                            row[size_t(x) * size_t(spp) + size_t(c)] = sample(c, x, y, z);
                if (TIFFWriteScanline(t, row.data(), uint32_t(y), uint16_t(plane)) != 1)
                    fail("a row was not written");
            }
        if (!TIFFWriteDirectory(t)) fail("a page was not written");
    }
    TIFFClose(t);
}

}  // namespace voxwall::test
