// voxwall/test/PngWrite.h — writing a grey PNG with libpng (test support, header-only; the test
// binary links libpng).
#pragma once

#include <png.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <filesystem>

namespace voxwall::test {

/// Writes `samples` (w x h, x fastest: uint8_t for an 8-bit, uint16_t in this machine's byte
/// order for a 16-bit PNG) as a grey PNG, with zlib level `level` (-1: libpng's default).
/// False when the file cannot be written.
template <class T>
bool writeGreyPng(const std::filesystem::path& p, uint32_t w, uint32_t h, const T* samples,
                  int level = -1) {
    static_assert(sizeof(T) == 1 || sizeof(T) == 2);
    FILE* fp = std::fopen(p.c_str(), "wb");
    if (!fp) return false;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(fp);
        return false;
    }
    png_init_io(png, fp);
    if (level >= 0) png_set_compression_level(png, level);
    png_set_IHDR(png, info, w, h, 8 * sizeof(T), PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if constexpr (sizeof(T) == 2 && std::endian::native == std::endian::little) png_set_swap(png);
    for (uint32_t y = 0; y < h; ++y)
        png_write_row(png, reinterpret_cast<png_const_bytep>(samples + size_t(y) * w));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return std::fclose(fp) == 0;
}

}  // namespace voxwall::test
