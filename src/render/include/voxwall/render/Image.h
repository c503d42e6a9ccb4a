// voxwall/render/Image.h — 8-bit RGBA images (row 0 at the TOP), PNG reading and writing.
//
// Rendered tiles are float premultiplied RGBA (see Framebuffer); an Image is what gets written:
// composited over the background and quantised. PNG through libpng.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace voxwall::render {

using Rgba8 = std::array<uint8_t, 4>;

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;  ///< width*height*4, rows top to bottom

    Image() = default;
    Image(int w, int h, Rgba8 fill = {0, 0, 0, 255});
    uint8_t* at(int x, int y) { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
    const uint8_t* at(int x, int y) const {
        return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
    }
    void fillRect(int x, int y, int w, int h, Rgba8 c);
    /// Copies src with its top-left at (x, y), clipped to this image.
    void blit(const Image& src, int x, int y);
    /// Box-filtered (area-averaging) resize to w x h.
    Image resized(int w, int h) const;
};

/// Float RGBA, premultiplied by alpha, rows top to bottom (what a tile render produces).
struct FloatImage {
    int width = 0, height = 0;
    std::vector<float> rgba;
    const float* at(int x, int y) const {
        return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
    }
    /// Composites over an opaque background (linear 0..1) and quantises to 8 bits.
    Image toImage(std::array<float, 3> background = {0, 0, 0}) const;
};

/// IoError naming the file if it cannot be written.
void writePng(const std::filesystem::path& path, const Image& image);
/// IoError / FormatError naming the file. Any PNG colour type is converted to 8-bit RGBA.
Image readPng(const std::filesystem::path& path);

/// Peak signal-to-noise ratio of the RGB channels in dB (infinity when identical).
double psnr(const Image& a, const Image& b);

}  // namespace voxwall::render
