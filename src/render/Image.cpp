// Image.cpp — image helpers and PNG I/O through libpng's simplified API.
#include "voxwall/render/Image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "voxwall/core/Error.h"

namespace voxwall::render {

Image::Image(int w, int h, Rgba8 fill) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4) {
    for (size_t i = 0; i < rgba.size(); i += 4) std::copy(fill.begin(), fill.end(), &rgba[i]);
}

void Image::fillRect(int x, int y, int w, int h, Rgba8 c) {
    const int x0 = std::max(x, 0), y0 = std::max(y, 0);
    const int x1 = std::min(x + w, width), y1 = std::min(y + h, height);
    for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i) std::copy(c.begin(), c.end(), at(i, j));
}

void Image::blit(const Image& src, int x, int y) {
    const int x0 = std::max(x, 0), y0 = std::max(y, 0);
    const int x1 = std::min(x + src.width, width), y1 = std::min(y + src.height, height);
    if (x1 <= x0) return;
    for (int j = y0; j < y1; ++j)
        std::copy_n(src.at(x0 - x, j - y), size_t(x1 - x0) * 4, at(x0, j));
}

Image Image::resized(int w, int h) const {
    Image out(w, h);
    if (width == 0 || height == 0) return out;
    const double sx = double(width) / w, sy = double(height) / h;
    for (int j = 0; j < h; ++j) {
        const double ya = j * sy, yb = (j + 1) * sy;
        for (int i = 0; i < w; ++i) {
            const double xa = i * sx, xb = (i + 1) * sx;
            double acc[4] = {0, 0, 0, 0}, wsum = 0;
            for (int y = int(ya); y < std::min(int(std::ceil(yb)), height); ++y) {
                const double wy = std::min(yb, y + 1.0) - std::max(ya, double(y));
                for (int x = int(xa); x < std::min(int(std::ceil(xb)), width); ++x) {
                    const double wgt = wy * (std::min(xb, x + 1.0) - std::max(xa, double(x)));
                    const uint8_t* p = at(x, y);
                    for (int c = 0; c < 4; ++c) acc[c] += wgt * p[c];
                    wsum += wgt;
                }
            }
            uint8_t* q = out.at(i, j);
            for (int c = 0; c < 4; ++c) q[c] = uint8_t(std::lround(acc[c] / std::max(wsum, 1e-12)));
        }
    }
    return out;
}

Image FloatImage::toImage(std::array<float, 3> background) const {
    Image out(width, height);
    for (size_t i = 0; i < size_t(width) * size_t(height); ++i) {
        const float* p = &rgba[i * 4];
        const float a = std::clamp(p[3], 0.0f, 1.0f);
        for (int c = 0; c < 3; ++c) {
            const float v = std::clamp(p[c] + (1.0f - a) * background[size_t(c)], 0.0f, 1.0f);
            out.rgba[i * 4 + size_t(c)] = uint8_t(std::lround(v * 255.0f));
        }
        out.rgba[i * 4 + 3] = 255;
    }
    return out;
}

void writePng(const std::filesystem::path& path, const Image& image) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    png.width = png_uint_32(image.width);
    png.height = png_uint_32(image.height);
    png.format = PNG_FORMAT_RGBA;
    if (!png_image_write_to_file(&png, path.c_str(), 0, image.rgba.data(), 0, nullptr))
        fail<IoError>(path, "cannot write PNG: {}", png.message);
}

Image readPng(const std::filesystem::path& path) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!std::filesystem::exists(path)) fail<IoError>(path, "no such file");
    if (!png_image_begin_read_from_file(&png, path.c_str()))
        fail<FormatError>(path, "not a readable PNG: {}", png.message);
    png.format = PNG_FORMAT_RGBA;
    Image img(int(png.width), int(png.height));
    if (!png_image_finish_read(&png, nullptr, img.rgba.data(), 0, nullptr))
        fail<FormatError>(path, "corrupt PNG: {}", png.message);
    return img;
}

double psnr(const Image& a, const Image& b) {
    VOXWALL_CHECK(a.width == b.width && a.height == b.height);
    double se = 0;
    const size_t n = size_t(a.width) * size_t(a.height);
    for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < 3; ++c) {
            const double d = double(a.rgba[i * 4 + c]) - double(b.rgba[i * 4 + c]);
            se += d * d;
        }
    if (se == 0) return std::numeric_limits<double>::infinity();
    const double mse = se / double(n * 3);
    return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace voxwall::render
