// PngSliceCodec.cpp — libpng's classic API. Everything between setjmp and the libpng calls is
// plain C data (PngJob), so the longjmp of an error skips no C++ destructor.
#include "voxwall/io/PngSliceCodec.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "ChannelCopy.h"
#include "FileHead.h"
#include "Resolution.h"
#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/ReadLimits.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

struct PngJob {
    FILE* fp = nullptr;
    png_structp png = nullptr;
    png_infop info = nullptr;
    char error[256] = {};
    // header
    png_uint_32 width = 0, height = 0;
    int bitDepth = 0, colorType = 0, channels = 0;
    png_uint_32 ppmX = 0, ppmY = 0;
    int physUnit = -1;
    bool hasTrns = false;
    png_color palette[256] = {};
    int paletteSize = 0;
    bool greyPalette = false;  // every entry r = g = b, no tRNS: read as 8-bit grey
    bool interlaced = false;
    // decode: the whole image into rows, or (take set) rows 0..rowsTo-1 one at a time into row,
    // each handed to take(ctx, y, row)
    png_bytep* rows = nullptr;
    png_uint_32 rowsTo = 0;
    png_bytep row = nullptr;
    void (*take)(void* ctx, png_uint_32 y, png_bytep row) = nullptr;
    void* ctx = nullptr;
};

extern "C" void pngOnError(png_structp png, png_const_charp msg) {
    auto* job = static_cast<PngJob*>(png_get_error_ptr(png));
    std::snprintf(job->error, sizeof job->error, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}
extern "C" void pngOnWarning(png_structp, png_const_charp) {}

// Palette (indexed colour) images, all in this one function: the samples they decode to (1 for a
// grey palette: every entry r = g = b and no tRNS, decoded as one index per byte and mapped by
// paletteToGrey; else RGB, or RGBA with a tRNS chunk; 0 for other images), and with `decode`
// libpng's expansion to those. Only C calls: runPng's frame may be left by longjmp.
int palette(PngJob& job, bool decode) {
    if (job.colorType != PNG_COLOR_TYPE_PALETTE) return 0;
    if (job.greyPalette) {
        if (decode && job.bitDepth < 8) png_set_packing(job.png);  // one index per byte
        return 1;
    }
    if (decode) {
        png_set_palette_to_rgb(job.png);
        if (job.hasTrns) png_set_tRNS_to_alpha(job.png);
    }
    return job.hasTrns ? 4 : 3;
}

// Reads the header, then (if rows is set) the image with our transforms. Returns false on a
// libpng error (message in job.error). Only C data lives in this frame.
bool runPng(PngJob& job, bool decode) {
    job.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &job, pngOnError, pngOnWarning);
    if (!job.png) {
        std::snprintf(job.error, sizeof job.error, "out of memory");
        return false;
    }
    job.info = png_create_info_struct(job.png);
    if (!job.info) {
        std::snprintf(job.error, sizeof job.error, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(job.png))) return false;
    png_init_io(job.png, job.fp);
    png_read_info(job.png, job.info);
    job.width = png_get_image_width(job.png, job.info);
    job.height = png_get_image_height(job.png, job.info);
    job.bitDepth = png_get_bit_depth(job.png, job.info);
    job.colorType = png_get_color_type(job.png, job.info);
    job.channels = png_get_channels(job.png, job.info);
    int unit = 0;
    if (png_get_pHYs(job.png, job.info, &job.ppmX, &job.ppmY, &unit)) job.physUnit = unit;
    job.hasTrns = png_get_valid(job.png, job.info, PNG_INFO_tRNS) != 0;
    job.interlaced = png_get_interlace_type(job.png, job.info) != PNG_INTERLACE_NONE;
    png_colorp pal = nullptr;
    int palSize = 0;
    if (job.colorType == PNG_COLOR_TYPE_PALETTE &&
        png_get_PLTE(job.png, job.info, &pal, &palSize) && pal && palSize > 0) {
        job.paletteSize = palSize > 256 ? 256 : palSize;
        std::memcpy(job.palette, pal, size_t(job.paletteSize) * sizeof(png_color));
        job.greyPalette = !job.hasTrns;
        for (int i = 0; i < job.paletteSize; ++i)
            if (pal[i].red != pal[i].green || pal[i].red != pal[i].blue) job.greyPalette = false;
    }
    if (!decode) return true;
    palette(job, true);
    if (job.colorType == PNG_COLOR_TYPE_GRAY && job.bitDepth < 8)
        png_set_expand_gray_1_2_4_to_8(job.png);
    if (job.bitDepth == 16) {
        const uint16_t one = 1;
        unsigned char first;
        std::memcpy(&first, &one, 1);
        if (first == 1) png_set_swap(job.png);  // PNG is big-endian; we are not
    }
    png_set_interlace_handling(job.png);  // Adam7: png_read_image then runs every pass
    png_read_update_info(job.png, job.info);
    if (job.take) {  // the first rowsTo rows of a non-interlaced image, no further
        for (png_uint_32 y = 0; y < job.rowsTo; ++y) {
            png_read_row(job.png, job.row, nullptr);
            job.take(job.ctx, y, job.row);
        }
        return true;
    }
    png_read_image(job.png, job.rows);
    png_read_end(job.png, nullptr);
    return true;
}

struct PngResult {
    PngJob job;
    ~PngResult() {
        if (job.png) png_destroy_read_struct(&job.png, job.info ? &job.info : nullptr, nullptr);
        if (job.fp) std::fclose(job.fp);
    }
};

void openPng(const fs::path& file, PngResult& r) {
    checkRegularFile(file);  // fopen of a FIFO would block forever
    r.job.fp = std::fopen(file.c_str(), "rb");
    if (!r.job.fp) fail<IoError>(file, "cannot open: {}", std::strerror(errno));
    unsigned char sig[8];
    if (std::fread(sig, 1, 8, r.job.fp) != 8 || png_sig_cmp(sig, 0, 8) != 0)
        fail<FormatError>(file, "not a PNG file");
    std::rewind(r.job.fp);
}

// A grey palette's indices (one byte per pixel, as decoded with png_set_packing) become their
// entries' grey values; an index past the palette is an error, not a guess.
void paletteToGrey(const fs::path& file, const PngJob& j, std::span<std::byte> indices) {
    for (std::byte& b : indices) {
        const int idx = int(b);
        if (idx >= j.paletteSize)
            fail<FormatError>(file, "palette index {} past the palette's {} entries", idx,
                              j.paletteSize);
        b = std::byte(j.palette[idx].red);
    }
}

// The samples per pixel libpng decodes to (with our transforms).
int decodedChannels(PngJob& j) {
    const int p = palette(j, false);
    return p > 0 ? p : j.channels;
}

// The layout, and (into keep) the decoded samples options chooses.
SliceLayout layoutOf(const fs::path& file, PngJob& j, const ReaderOptions& options,
                     std::vector<int>* keep = nullptr) {
    const int dc = decodedChannels(j);
    if (j.colorType == PNG_COLOR_TYPE_PALETTE && j.paletteSize == 0)
        fail<FormatError>(file, "palette PNG without a palette (PLTE)");
    const bool colour = (j.colorType & PNG_COLOR_MASK_COLOR) != 0 && !j.greyPalette;
    SliceLayout l;
    const std::vector<int> k =
        applyChannels(file, options, fileChannels(file, dc, colour, j.bitDepth != 16), l);
    if (keep) *keep = k;
    checkDims(file, {int64_t(j.width), int64_t(j.height), 1}, "PNG size");
    // The image data is one zlib stream of a filter byte and the packed samples per row: a file
    // too small to inflate to that is truncated, known before any buffer is allocated.
    std::error_code ec;
    const uint64_t fileSize = fs::file_size(file, ec);
    const uint64_t rowBytes =
        (uint64_t(j.width) * uint64_t(j.channels) * uint64_t(j.bitDepth) + 7) / 8;
    const uint64_t needed = uint64_t(j.height) * (1 + rowBytes);
    if (!ec && maxInflated(fileSize) < needed)
        fail<FormatError>(file,
                          "truncated: a {}x{} PNG needs {} bytes of image data, a file of {} "
                          "bytes can inflate to at most {}",
                          j.width, j.height, needed, fileSize, maxInflated(fileSize));
    l.width = j.width;
    l.height = j.height;
    l.type = j.bitDepth == 16 ? ScalarType::UInt16 : ScalarType::UInt8;
    // pHYs in pixels per metre (Resolution.h: 72/96 dpi are display defaults, not a size).
    if (j.physUnit == PNG_RESOLUTION_METER) {
        const auto x = pixelSizeMm(j.ppmX, ResolutionUnit::Metre);
        const auto y = pixelSizeMm(j.ppmY, ResolutionUnit::Metre);
        if (x && y) l.spacing = std::array<double, 3>{*x, *y, 1.0};
    }
    return l;
}

}  // namespace

bool PngSliceCodec::looksLike(const fs::path& path) {
    const std::string head = fileHead(path, 8);
    return head.size() == 8 &&
           png_sig_cmp(reinterpret_cast<png_const_bytep>(head.data()), 0, 8) == 0;
}

SliceLayout PngSliceCodec::probe(const fs::path& file) {
    PngResult r;
    openPng(file, r);
    if (!runPng(r.job, false)) fail<FormatError>(file, "corrupt PNG: {}", r.job.error);
    mRegions = mRegions && !r.job.interlaced;
    // pHYs of 0 pixels per metre is no pixel size: the default, said once for the stack.
    if (!std::exchange(mProbed, true) && r.job.physUnit == PNG_RESOLUTION_METER &&
        (r.job.ppmX == 0 || r.job.ppmY == 0))
        unknownSize(file, fmt::format("pHYs {}/{} pixels per metre", r.job.ppmX, r.job.ppmY),
                    r.job.ppmX == 0 ? 'x' : 'y');
    return layoutOf(file, r.job, mOptions);
}

namespace {
// Opens a slice for decoding: reads its header, checks its layout against the one every slice of
// the stack shares (and, for a region, that it is not interlaced), then starts again for the
// decoding pass, now that the layout is known to fit. Returns the layout; `keep` the channels.
SliceLayout openChecked(const fs::path& file, const ReaderOptions& options,
                        const SliceLayout& layout, bool region, PngResult& r,
                        std::vector<int>& keep) {
    openPng(file, r);
    if (!runPng(r.job, false)) fail<FormatError>(file, "corrupt PNG: {}", r.job.error);
    const SliceLayout l = layoutOf(file, r.job, options, &keep);
    const bool interlaced = region && r.job.interlaced;
    if (!(l == layout) || interlaced)
        fail<FormatError>(file, "slice is {}x{} {}{}, the others are {}x{} {}", l.width, l.height,
                          scalarTypeName(l.type), interlaced ? " (interlaced)" : "", layout.width,
                          layout.height, scalarTypeName(layout.type));
    png_destroy_read_struct(&r.job.png, &r.job.info, nullptr);
    r.job.png = nullptr;
    r.job.info = nullptr;
    std::rewind(r.job.fp);
    return l;
}

// Where decodeRegion's rows go: the rect's part of each row from y0 on, its channels chosen.
struct RegionRows {
    const fs::path* file;
    const PngJob* job;
    const std::vector<int>* keep;
    size_t x0, x1, y0, channels, bytes;
    std::byte* dst;
};
void takeRegionRow(void* ctx, png_uint_32 y, png_bytep row) {
    auto& c = *static_cast<RegionRows*>(ctx);
    if (y < c.y0) return;
    auto* at = reinterpret_cast<std::byte*>(row) + c.x0 * c.channels * c.bytes;
    const size_t n = c.x1 - c.x0;
    if (c.job->greyPalette) paletteToGrey(*c.file, *c.job, std::span(at, n));
    copyChannels(at, c.channels, *c.keep, n, c.bytes,
                 c.dst + (y - c.y0) * n * c.keep->size() * c.bytes, c.keep->size());
}
}  // namespace

void PngSliceCodec::decodeRegion(const fs::path& file, const SliceLayout& layout, const Box3i& rect,
                                 std::span<std::byte> dst) {
    PngResult r;
    std::vector<int> keep;
    const SliceLayout l = openChecked(file, mOptions, layout, true, r, keep);
    const size_t bytes = scalarBytes(l.type), ch = size_t(decodedChannels(r.job));
    VOXWALL_CHECK(dst.size() == size_t(rect.size().x * rect.size().y) * keep.size() * bytes);
    LazyBuffer row(size_t(l.width) * ch * bytes);
    RegionRows ctx{
        &file, &r.job, &keep,     size_t(rect.lo.x), size_t(rect.hi.x), size_t(rect.lo.y),
        ch,    bytes,  dst.data()};
    r.job.row = reinterpret_cast<png_bytep>(row.data());
    r.job.rowsTo = png_uint_32(rect.hi.y);
    r.job.take = takeRegionRow;
    r.job.ctx = &ctx;
    if (!runPng(r.job, true)) fail<FormatError>(file, "corrupt or truncated PNG: {}", r.job.error);
}

void PngSliceCodec::decode(const fs::path& file, const SliceLayout& layout,
                           std::span<std::byte> dst) {
    PngResult r;
    std::vector<int> keep;
    const SliceLayout l = openChecked(file, mOptions, layout, false, r, keep);
    const size_t bytes = scalarBytes(l.type), ch = size_t(decodedChannels(r.job)),
                 w = size_t(l.width);
    bool direct = keep.size() == ch;
    for (size_t j = 0; direct && j < keep.size(); ++j) direct = keep[j] == int(j);
    LazyBuffer pixels;  // filled only as rows decode
    std::vector<png_bytep> rows(size_t(l.height));
    if (direct) {
        for (size_t y = 0; y < rows.size(); ++y)
            rows[y] = reinterpret_cast<png_bytep>(dst.data() + y * w * ch * bytes);
    } else {
        pixels.resize(w * size_t(l.height) * ch * bytes);
        for (size_t y = 0; y < rows.size(); ++y)
            rows[y] = reinterpret_cast<png_bytep>(pixels.data() + y * w * ch * bytes);
    }
    r.job.rows = rows.data();
    if (!runPng(r.job, true)) fail<FormatError>(file, "corrupt or truncated PNG: {}", r.job.error);
    if (r.job.greyPalette)
        paletteToGrey(file, r.job,
                      std::span(direct ? dst.data() : pixels.data(), w * size_t(l.height)));
    if (!direct)
        copyChannels(pixels.data(), ch, keep, w * size_t(l.height), bytes, dst.data(), keep.size());
}

}  // namespace voxwall::io
