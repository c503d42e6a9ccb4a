// TestFiles.h — temp folders and small helpers for the io tests (files are made at test time).
#pragma once

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/test/FileBytes.h"

namespace voxwall::io::test {

namespace fs = std::filesystem;

/// A fresh temporary folder, removed at the end of the test.
class TempDir {
  public:
    TempDir() {
        const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
        mPath = fs::temp_directory_path() /
                fmt::format("voxwall-io-{}-{}-{}", t ? t->name() : "x", ::getpid(), counter()++);
        fs::remove_all(mPath);
        fs::create_directories(mPath);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(mPath, ec);
    }
    const fs::path& path() const { return mPath; }
    fs::path operator/(const std::string& name) const { return mPath / name; }

  private:
    static int& counter() {
        static int c = 0;
        return c;
    }
    fs::path mPath;
};

inline void writeBytes(const fs::path& p, const void* data, size_t n) {
    std::ofstream f(p, std::ios::binary);
    f.write(static_cast<const char*>(data), std::streamsize(n));
}
template <class T>
void writeVector(const fs::path& p, const std::vector<T>& v) {
    writeBytes(p, v.data(), v.size() * sizeof(T));
}
inline void writeText(const fs::path& p, const std::string& s) {
    writeBytes(p, s.data(), s.size());
}

inline std::vector<std::byte> readBytes(const fs::path& p) {
    return voxwall::test::readFileBytes(p);
}

/// Reads a whole volume through the streaming interface (a VolumeReader or a SourceReader), in
/// slabs of `slab` slices.
template <class Reader>
std::vector<std::byte> readAll(Reader& r, int64_t slab = 3) {
    std::vector<std::byte> out(r.info().sliceBytes() * uint64_t(r.info().dims.z));
    for (int64_t z = 0; z < r.info().dims.z; z += slab) {
        const int64_t n = std::min(slab, r.info().dims.z - z);
        r.readSlices(z, n,
                     std::span(out).subspan(size_t(z) * r.info().sliceBytes(),
                                            size_t(n) * r.info().sliceBytes()));
    }
    return out;
}

/// Expects readRegion of boxes of every shape (corners, odd sizes, whole rows, one voxel) to give
/// what the whole volume holds there, for a reader that reads regions.
template <class Reader>
void expectRegionsMatch(Reader& r) {
    ASSERT_TRUE(r.readsRegions());
    const Vec3i d = r.info().dims;
    const uint64_t vb = r.info().sliceBytes() / r.info().sliceSamples();
    const auto all = readAll(r, d.z);
    const Box3i boxes[] = {{{0, 0, 0}, {1, 1, 1}},
                           {{0, 0, 0}, d},
                           {{0, 0, 0}, {d.x, (d.y + 1) / 2, std::min<int64_t>(d.z, 2)}},
                           {{d.x / 3, d.y / 4, d.z / 2}, {d.x, d.y, d.z}},
                           {{1 % d.x, 1 % d.y, 0}, {std::max<int64_t>(2, d.x - 1), d.y, 1}},
                           {{d.x - 1, d.y - 1, d.z - 1}, d}};
    for (const Box3i& b0 : boxes) {
        const Box3i b = intersect(b0, {{0, 0, 0}, d});
        if (b.empty()) continue;
        std::vector<std::byte> got(size_t(b.volume()) * vb), want;
        r.readRegion(b, got);
        for (int64_t z = b.lo.z; z < b.hi.z; ++z)
            for (int64_t y = b.lo.y; y < b.hi.y; ++y) {
                const auto* row = all.data() + size_t(((z * d.y + y) * d.x + b.lo.x) * int64_t(vb));
                want.insert(want.end(), row, row + size_t(b.size().x) * vb);
            }
        EXPECT_TRUE(got == want) << toString(b.lo) << " - " << toString(b.hi);
    }
}

template <class T>
std::vector<T> readAllAs(VolumeReader& r, int64_t slab = 3) {
    auto b = readAll(r, slab);
    std::vector<T> v(b.size() / sizeof(T));
    std::memcpy(v.data(), b.data(), b.size());
    return v;
}

/// Expects `f` to throw E with a message naming `file`.
template <class E, class F>
void expectError(F&& f, const fs::path& file, const std::string& mentions = "") {
    try {
        f();
        ADD_FAILURE() << "no exception; expected one naming " << file;
    } catch (const E& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
        if (!mentions.empty()) {
            EXPECT_NE(msg.find(mentions), std::string::npos) << msg;
        }
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "wrong exception type: " << e.what();
    }
}

/// `file` holds the R,G,B samples 1..6 of two voxels: read whole it is rgb, and channel k alone
/// is {k + 1, k + 4}.
inline void expectRgbOfTwoVoxels(const fs::path& file, int k) {
    auto all = openVolume(file, {});
    EXPECT_EQ(all->info().interpretation, Interpretation::Rgb);
    EXPECT_EQ(readAllAs<uint8_t>(*all), (std::vector<uint8_t>{1, 2, 3, 4, 5, 6}));
    ReaderOptions o;
    o.channels = {k};
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(file, o)),
              (std::vector<uint8_t>{uint8_t(k + 1), uint8_t(k + 4)}));
}

/// Opening `file` with default options and reading all of it throws a FormatError naming it.
inline void expectReadError(const fs::path& file, const std::string& mentions = "") {
    expectError<FormatError>(
        [&] {
            auto r = openVolume(file, {});
            readAll(*r);
        },
        file, mentions);
}

inline bool haveCommand(const std::string& cmd) {
    return std::system(("command -v " + cmd + " > /dev/null 2>&1").c_str()) == 0;
}

// The one PNG writer of the io tests (PngSliceCodecTest, ChannelReadersTest).
// Writes a PNG of the given colour type and depth; samples as 16-bit values, packed by libpng.
// `ppm`: a pHYs chunk of ppm x 2*ppm pixels per metre; a palette type writes `palette` and, when
// `alpha` is not empty, a tRNS chunk with those alphas.
inline void writePng(const fs::path& p, uint32_t w, uint32_t h, int colorType, int depth,
                     const std::vector<uint16_t>& samples, uint32_t ppm = 0,
                     bool interlaced = false,
                     std::vector<png_color> palette = {{0, 0, 0}, {255, 255, 255}},
                     std::vector<png_byte> alpha = {}) {
    FILE* fp = std::fopen(p.c_str(), "wb");
    ASSERT_TRUE(fp);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    ASSERT_EQ(setjmp(png_jmpbuf(png)), 0);
    png_init_io(png, fp);
    png_set_IHDR(png, info, w, h, depth, colorType,
                 interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (colorType == PNG_COLOR_TYPE_PALETTE) {
        png_set_PLTE(png, info, palette.data(), int(palette.size()));
        if (!alpha.empty()) png_set_tRNS(png, info, alpha.data(), int(alpha.size()), nullptr);
    }
    if (ppm) png_set_pHYs(png, info, ppm, ppm * 2, PNG_RESOLUTION_METER);
    png_write_info(png, info);
    const int ch = colorType == PNG_COLOR_TYPE_RGBA         ? 4
                   : colorType == PNG_COLOR_TYPE_RGB        ? 3
                   : colorType == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                                                            : 1;
    const size_t rowBytes = png_get_rowbytes(png, info);
    std::vector<uint8_t> image(rowBytes * h, 0);
    std::vector<png_bytep> rows(h);
    for (uint32_t y = 0; y < h; ++y) {
        uint8_t* row = image.data() + y * rowBytes;
        rows[y] = row;
        for (uint32_t i = 0; i < w * uint32_t(ch); ++i) {
            const uint16_t v = samples[y * w * uint32_t(ch) + i];
            if (depth == 16) {
                row[2 * i] = uint8_t(v >> 8);
                row[2 * i + 1] = uint8_t(v);
            } else if (depth == 8) {
                row[i] = uint8_t(v);
            } else {  // packed, most significant bits first
                const uint32_t bit = i * uint32_t(depth);
                row[bit / 8] |= uint8_t(v << (8 - depth - bit % 8));
            }
        }
    }
    png_write_image(png, rows.data());  // all Adam7 passes when interlaced
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
}

}  // namespace voxwall::io::test
