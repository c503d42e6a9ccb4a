// TiffReader.cpp — libtiff decoding of strips and tiles, with its error handler redirected into
// our exceptions (libtiff would print to stderr and carry on otherwise).
#include "voxwall/io/TiffReader.h"

#include <tiffio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <fstream>
#include <mutex>

#include "ChannelCopy.h"
#include "FileHead.h"
#include "Resolution.h"
#include "Spacing.h"
#include "TiffLayout.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/ReadLimits.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

thread_local std::string tLastError;

void onTiffError(const char* module, const char* fmt, va_list ap) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    tLastError = module && *module ? fmt::format("{}: {}", module, buf) : std::string(buf);
    // One line: libtiff messages sometimes carry newlines.
    for (char& c : tLastError)
        if (c == '\n' || c == '\r') c = ' ';
}
void onTiffWarning(const char*, const char*, va_list) {
}  // unknown tags etc.: not the user's problem

void installHandlers() {
    static std::once_flag once;
    std::call_once(once, [] {
        TIFFSetErrorHandler(onTiffError);
        TIFFSetWarningHandler(onTiffWarning);
    });
}

std::string lastError() {
    return tLastError.empty() ? std::string("unknown libtiff error") : tLastError;
}

TIFF* openTiff(const fs::path& path) {
    installHandlers();
    checkRegularFile(path);  // libtiff's open of a FIFO would block forever
    std::error_code ec;
    const uint64_t size = fs::file_size(path, ec);
    tLastError.clear();
    // libtiff's own allocations (strip offset arrays, estimated byte counts, codec buffers) are
    // bounded by what a file of this size can need: a few-byte header claiming 2^31 strips is
    // refused instead of costing gigabytes. Sample buffers are ours (decodePage).
    TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
    TIFFOpenOptionsSetMaxSingleMemAlloc(
        opts, tmsize_t(std::max<uint64_t>(uint64_t(256) << 20, ec ? 0 : 4 * size)));
    // m: no memory mapping, so truncation is an error not SIGBUS
    TIFF* t = TIFFOpenExt(path.c_str(), "rm", opts);
    TIFFOpenOptionsFree(opts);
    if (!t) fail<FormatError>(path, "cannot read as TIFF: {}", lastError());
    return t;
}

// The most a strip or tile of `encoded` bytes can decode to with this compression: the codec's
// largest expansion (uncompressed 1, PackBits 64, LZW below 4096 from its 9..12-bit codes of at
// most 4096 bytes, Deflate 1032). Other codecs (ZSTD, LZMA, ...) have no useful bound; their
// buffers still cost memory only as they decode (LazyBuffer).
std::optional<uint64_t> maxDecoded(uint16_t compression, uint64_t encoded) {
    switch (compression) {
        case COMPRESSION_NONE:
            return encoded;
        case COMPRESSION_PACKBITS:
            return encoded * 64 + 128;
        case COMPRESSION_LZW:
            return encoded * 4096 + 4096;
        case COMPRESSION_ADOBE_DEFLATE:
        case COMPRESSION_DEFLATE:
            return maxInflated(encoded);
        default:
            return std::nullopt;
    }
}

// Every strip or tile of the current page must lie inside the file and be able to decode to the
// size it is meant to have: checked from the directory alone, before any buffer is allocated.
void checkStriles(TIFF* t, const fs::path& path) {
    std::error_code ec;
    const uint64_t fileSize = fs::file_size(path, ec);
    if (ec) fail<IoError>(path, "cannot read: {}", ec.message());
    uint16_t compression = COMPRESSION_NONE;
    TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &compression);
    const bool tiled = TIFFIsTiled(t);
    const uint32_t n = tiled ? TIFFNumberOfTiles(t) : TIFFNumberOfStrips(t);
    const char* what = tiled ? "tile" : "strip";
    uint32_t h = 0, rps = 0;
    TIFFGetField(t, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rps);
    rps = std::min<uint32_t>(std::max<uint32_t>(rps, 1), std::max<uint32_t>(h, 1));
    const uint64_t perPlane = std::max<uint64_t>(1, (uint64_t(h) + rps - 1) / rps);
    for (uint32_t i = 0; i < n; ++i) {
        const uint64_t row0 = (i % perPlane) * rps;
        const uint64_t decodedBytes =
            tiled ? uint64_t(TIFFTileSize64(t))
                  : uint64_t(TIFFVStripSize64(
                        t, uint32_t(std::min<uint64_t>(rps, h > row0 ? h - row0 : 0))));
        int err = 0;
        const uint64_t off = TIFFGetStrileOffsetWithErr(t, i, &err);
        const uint64_t len = err ? 0 : TIFFGetStrileByteCountWithErr(t, i, &err);
        if (err) fail<FormatError>(path, "corrupt TIFF {} table: {}", what, lastError());
        if (off > fileSize || len > fileSize - off)
            fail<FormatError>(path,
                              "truncated: TIFF {} {} at byte {} ({} bytes) ends past the end of "
                              "the file ({} bytes)",
                              what, i, off, len, fileSize);
        const auto most = maxDecoded(compression, len);
        if (most && *most < decodedBytes)
            fail<FormatError>(path,
                              "truncated: TIFF {} {} needs {} decoded bytes, its {} stored bytes "
                              "can hold at most {}",
                              what, i, decodedBytes, len, *most);
    }
}

struct TiffCloser {
    TIFF* t;
    ~TiffCloser() {
        if (t) TIFFClose(t);
    }
};

struct PageLayout {
    SliceLayout slice;
    uint16_t spp = 1, bps = 8, planar = PLANARCONFIG_CONTIG, photometric = PHOTOMETRIC_MINISBLACK;
    uint16_t compression = COMPRESSION_NONE;
    bool regions = false;  ///< a part is read at the cost of a row, a tile or a small strip
};

// The most a strip or tile may decode to for a page to be read in parts (regions).
constexpr uint64_t kMaxPartBytes = uint64_t{16} << 20;

// Voxel size, where the file records one: ImageJ stacks (pixels per ImageJ unit, "spacing=" for
// z, in ImageJ's unit, usually microns), else X/YResolution in inch or centimetre units by the
// rule PNG follows too (Resolution.h: 72 and 96 dpi are display defaults, not voxel sizes).
std::optional<std::array<double, 3>> tiffSpacing(TIFF* t, const fs::path& path, bool say = true) {
    float xr = 0, yr = 0;
    uint16_t unit = RESUNIT_INCH;
    TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &unit);
    const bool stated =
        TIFFGetField(t, TIFFTAG_XRESOLUTION, &xr) && TIFFGetField(t, TIFFTAG_YRESOLUTION, &yr);
    const bool haveRes = stated && xr > 0 && yr > 0 && std::isfinite(xr) && std::isfinite(yr);
    // A resolution of 0 pixels per unit is no pixel size: the default, said.
    if (say && stated && !haveRes)
        unknownSize(path, fmt::format("X/YResolution {}/{}", xr, yr), xr > 0 ? 'y' : 'x');
    char* desc = nullptr;
    if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc &&
        std::string_view(desc).rfind("ImageJ=", 0) == 0) {
        const std::string d(desc);
        double z = 1.0;
        const size_t at = d.find("\nspacing=");
        if (at != std::string::npos) {
            const char* text = d.c_str() + at + 9;
            char* end = nullptr;
            z = std::strtod(text, &end);
            if (end == text || !(*end == '\0' || *end == '\n' || *end == '\r') ||
                !std::isfinite(z) || !(z > 0))
                fail<FormatError>(
                    path, "ImageJ description spacing={}: not a size above 0",
                    d.substr(at + 9, std::min<size_t>(d.find('\n', at + 1) - at - 9, 40)));
        }
        if (haveRes) return std::array<double, 3>{1.0 / xr, 1.0 / yr, z};
        return std::array<double, 3>{1.0, 1.0, z};
    }
    if (!haveRes) return std::nullopt;
    const ResolutionUnit u = unit == RESUNIT_CENTIMETER ? ResolutionUnit::Centimetre
                             : unit == RESUNIT_INCH     ? ResolutionUnit::Inch
                                                        : ResolutionUnit::None;
    const auto x = pixelSizeMm(xr, u), y = pixelSizeMm(yr, u);
    if (x && y) return std::array<double, 3>{*x, *y, 1.0};
    return std::nullopt;
}

PageLayout probePage(TIFF* t, const fs::path& path) {
    PageLayout p;
    uint32_t w = 0, h = 0;
    uint16_t fmt = SAMPLEFORMAT_UINT, compression = COMPRESSION_NONE;
    if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &w) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &h) ||
        w == 0 || h == 0)
        fail<FormatError>(path, "TIFF page without image size");
    TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &p.bps);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &p.spp);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &fmt);
    TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &p.planar);
    TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &compression);
    if (!TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &p.photometric))
        p.photometric = PHOTOMETRIC_MINISBLACK;
    if (!TIFFIsCODECConfigured(compression))
        fail<FormatError>(path, "unsupported TIFF compression {}", compression);
    if (p.photometric == PHOTOMETRIC_PALETTE)
        fail<FormatError>(path, "palette (indexed colour) TIFF is not supported");
    if (p.photometric == PHOTOMETRIC_YCBCR || compression == COMPRESSION_OJPEG ||
        compression == COMPRESSION_JPEG)
        fail<FormatError>(path, "JPEG/YCbCr TIFF is not supported (lossy colour)");
    if (p.spp < 1) fail<FormatError>(path, "TIFF page with 0 samples per pixel");
    std::optional<ScalarType> type;
    if (fmt == SAMPLEFORMAT_UINT || fmt == SAMPLEFORMAT_VOID) {
        type = p.bps == 8    ? ScalarType::UInt8
               : p.bps == 16 ? ScalarType::UInt16
               : p.bps == 32 ? ScalarType::UInt32
                             : std::optional<ScalarType>{};
    } else if (fmt == SAMPLEFORMAT_INT) {
        type = p.bps == 8    ? ScalarType::Int8
               : p.bps == 16 ? ScalarType::Int16
               : p.bps == 32 ? ScalarType::Int32
                             : std::optional<ScalarType>{};
    } else if (fmt == SAMPLEFORMAT_IEEEFP) {
        type = p.bps == 32   ? ScalarType::Float32
               : p.bps == 64 ? ScalarType::Float64
                             : std::optional<ScalarType>{};
    }
    if (!type)
        fail<FormatError>(path, "unsupported TIFF samples: {} bits, sample format {}", p.bps, fmt);
    checkDims(path, {int64_t(w), int64_t(h), 1}, "TIFF page size");
    checkStriles(t, path);
    p.slice.width = w;
    p.slice.height = h;
    p.slice.type = *type;
    p.compression = compression;
    // Uncompressed rows are read where they lie; a compressed strip or tile is decoded whole.
    p.regions = compression == COMPRESSION_NONE ||
                uint64_t(TIFFIsTiled(t) ? TIFFTileSize64(t) : TIFFStripSize64(t)) <= kMaxPartBytes;
    return p;
}

// 0 is white: invert unsigned data so that bright stays bright.
void invertMinIsWhite(const PageLayout& p, std::byte* data, size_t samples) {
    if (p.photometric != PHOTOMETRIC_MINISWHITE) return;
    if (p.slice.type == ScalarType::UInt8)
        for (size_t i = 0; i < samples; ++i) data[i] = std::byte(255 - uint8_t(data[i]));
    else if (p.slice.type == ScalarType::UInt16)
        for (size_t i = 0; i < samples; ++i) {
            uint16_t v;
            std::memcpy(&v, data + 2 * i, 2);
            v = uint16_t(65535 - v);
            std::memcpy(data + 2 * i, &v, 2);
        }
}

constexpr int kFirst = 0;

// Columns [x0, x1) and rows [y0, y1) of a page.
struct PageRect {
    size_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// Rows of the rect of an uncompressed stripped plane, each read where it lies in the file (one
// pread a row: a strip of the whole image costs no more than the rows asked for).
void readRawRows(TIFF* t, const fs::path& path, const PageLayout& p, uint16_t plane, size_t spp,
                 std::span<const int> keep, const PageRect& r, std::byte* dst, size_t dstChannels,
                 size_t dstFirst) {
    const size_t bytes = scalarBytes(p.slice.type);
    const size_t w = size_t(p.slice.width), rw = r.x1 - r.x0;
    uint32_t rps = 0;
    TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rps);
    rps = std::min<uint32_t>(std::max<uint32_t>(rps, 1), uint32_t(p.slice.height));
    LazyBuffer row(rw * spp * bytes);
    for (size_t y = r.y0; y < r.y1; ++y) {
        const tstrip_t idx = TIFFComputeStrip(t, uint32_t(y), plane);
        int err = 0;
        const uint64_t start = TIFFGetStrileOffsetWithErr(t, idx, &err);
        const uint64_t len = err ? 0 : TIFFGetStrileByteCountWithErr(t, idx, &err);
        const uint64_t at = (uint64_t(y % rps) * w + r.x0) * spp * bytes;
        if (err || at + row.size() > len)
            fail<FormatError>(path, "truncated TIFF strip {}: {} bytes, row {} needs {}", idx, len,
                              y, at + row.size());
        size_t done = 0;
        while (done < row.size()) {
            const ssize_t n = ::pread(TIFFFileno(t), row.data() + done, row.size() - done,
                                      off_t(start + at + done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) fail<FormatError>(path, "cannot read TIFF strip {} (row {})", idx, y);
            done += size_t(n);
        }
        if (TIFFIsByteSwapped(t) && bytes > 1) byteSwap(row.span(), bytes);
        invertMinIsWhite(p, row.data(), rw * spp);
        copyChannels(row.data(), spp, keep, rw, bytes, dst + (y - r.y0) * rw * dstChannels * bytes,
                     dstChannels, dstFirst);
    }
}

// Decodes one plane of a page (all of a chunky page: spp samples per voxel) and copies samples
// keep[0..] of its rect `r` into channels dstFirst.. of dst (the rect's voxels, row by row).
void decodePlane(TIFF* t, const fs::path& path, const PageLayout& p, uint16_t plane, size_t spp,
                 std::span<const int> keep, const PageRect& r, std::span<std::byte> dst,
                 size_t dstChannels, size_t dstFirst) {
    const size_t bytes = scalarBytes(p.slice.type);
    const size_t w = size_t(p.slice.width), h = size_t(p.slice.height), rw = r.x1 - r.x0;
    const bool whole = r.x0 == 0 && r.y0 == 0 && r.x1 == w && r.y1 == h;
    tLastError.clear();
    if (!whole && !TIFFIsTiled(t) && p.compression == COMPRESSION_NONE)
        return readRawRows(t, path, p, plane, spp, keep, r, dst.data(), dstChannels, dstFirst);
    if (TIFFIsTiled(t)) {
        uint32_t tw = 0, th = 0;
        TIFFGetField(t, TIFFTAG_TILEWIDTH, &tw);
        TIFFGetField(t, TIFFTAG_TILELENGTH, &th);
        if (tw == 0 || th == 0) fail<FormatError>(path, "tiled TIFF without tile size");
        const tmsize_t tileBytes = TIFFTileSize(t);
        if (tileBytes <= 0) fail<FormatError>(path, "TIFF tile size {}x{} is too large", tw, th);
        LazyBuffer tile{size_t(tileBytes)};  // checkStriles: its stored bytes can fill it
        if (tile.size() < size_t(tw) * th * spp * bytes)
            fail<FormatError>(path, "inconsistent TIFF tile size");
        for (size_t y0 = r.y0 / th * th; y0 < r.y1; y0 += th)
            for (size_t x0 = r.x0 / tw * tw; x0 < r.x1; x0 += tw) {
                const ttile_t idx = TIFFComputeTile(t, uint32_t(x0), uint32_t(y0), 0, plane);
                if (TIFFReadEncodedTile(t, idx, tile.data(), tmsize_t(tile.size())) < 0)
                    fail<FormatError>(path, "corrupt or truncated TIFF tile {}: {}", idx,
                                      lastError());
                invertMinIsWhite(p, tile.data(), size_t(tw) * th * spp);
                const size_t cx0 = std::max(x0, r.x0), cx1 = std::min({x0 + tw, w, r.x1});
                const size_t cy0 = std::max(y0, r.y0), cy1 = std::min({y0 + th, h, r.y1});
                for (size_t y = cy0; y < cy1; ++y)
                    copyChannels(tile.data() + ((y - y0) * tw + cx0 - x0) * spp * bytes, spp, keep,
                                 cx1 - cx0, bytes,
                                 dst.data() + ((y - r.y0) * rw + cx0 - r.x0) * dstChannels * bytes,
                                 dstChannels, dstFirst);
            }
    } else {
        uint32_t rps = 0;
        TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rps);
        rps = std::min<uint32_t>(std::max<uint32_t>(rps, 1), uint32_t(h));
        LazyBuffer strip(size_t(rps) * w * spp * bytes);  // filled only as it decodes
        for (size_t y0 = r.y0 / rps * rps; y0 < r.y1; y0 += rps) {
            const tstrip_t idx = TIFFComputeStrip(t, uint32_t(y0), plane);
            // The strip's rows up to the rect's last (a decode of the strip's first bytes).
            const size_t rows = std::min<size_t>({rps, h - y0, r.y1 - y0});
            const tmsize_t want = tmsize_t(rows * w * spp * bytes);
            const tmsize_t got = TIFFReadEncodedStrip(t, idx, strip.data(), want);
            if (got < want)
                fail<FormatError>(path, "corrupt or truncated TIFF strip {}: {}", idx,
                                  got < 0 ? lastError() : fmt::format("{} of {} bytes", got, want));
            invertMinIsWhite(p, strip.data(), rows * w * spp);
            if (whole) {
                copyChannels(strip.data(), spp, keep, rows * w, bytes,
                             dst.data() + y0 * w * dstChannels * bytes, dstChannels, dstFirst);
                continue;
            }
            for (size_t y = std::max(y0, r.y0); y < y0 + rows; ++y)
                copyChannels(strip.data() + ((y - y0) * w + r.x0) * spp * bytes, spp, keep, rw,
                             bytes, dst.data() + (y - r.y0) * rw * dstChannels * bytes, dstChannels,
                             dstFirst);
        }
    }
}

// Decodes samples keep[0..] of the page into channels dstFirst.. of dst, a slice of dstChannels
// interleaved samples per voxel. Chunky pages are read once; planar ones (PlanarConfig 2) one
// plane per kept sample.
void decodePage(TIFF* t, const fs::path& path, const PageLayout& p, std::span<const int> keep,
                const PageRect& r, std::span<std::byte> dst, size_t dstChannels, size_t dstFirst) {
    const size_t bytes = scalarBytes(p.slice.type);
    VOXWALL_CHECK(r.x0 < r.x1 && r.x1 <= size_t(p.slice.width) && r.y0 < r.y1 &&
                  r.y1 <= size_t(p.slice.height));
    VOXWALL_CHECK(dst.size() == (r.x1 - r.x0) * (r.y1 - r.y0) * dstChannels * bytes);
    VOXWALL_CHECK(dstFirst + keep.size() <= dstChannels);
    const bool separate = p.planar == PLANARCONFIG_SEPARATE && p.spp > 1;
    if (separate) {
        for (size_t j = 0; j < keep.size(); ++j)
            decodePlane(t, path, p, uint16_t(keep[j]), 1, std::span(&kFirst, 1), r, dst,
                        dstChannels, dstFirst + j);
        return;
    }
    decodePlane(t, path, p, 0, p.spp, keep, r, dst, dstChannels, dstFirst);
}

PageRect wholePage(const PageLayout& p) {
    return {0, 0, size_t(p.slice.width), size_t(p.slice.height)};
}

bool reducedResolution(TIFF* t) {
    uint32_t sub = 0;
    return TIFFGetField(t, TIFFTAG_SUBFILETYPE, &sub) && (sub & FILETYPE_REDUCEDIMAGE);
}

}  // namespace

bool TiffReader::looksLike(const fs::path& path) {
    const std::string head = fileHead(path, 4);
    if (head.size() != 4) return false;
    const auto* m = reinterpret_cast<const unsigned char*>(head.data());
    const bool ii = m[0] == 'I' && m[1] == 'I' && (m[2] == 42 || m[2] == 43) && m[3] == 0;
    const bool mm = m[0] == 'M' && m[1] == 'M' && m[2] == 0 && (m[3] == 42 || m[3] == 43);
    return ii || mm;
}

TiffReader::TiffReader(const fs::path& path, const ReaderOptions& options) : mPath(path) {
    TIFF* t = openTiff(path);
    mTiff = t;
    try {
        scanPages(options);
    } catch (...) {
        TIFFClose(t);  // the destructor does not run for a constructor that throws
        mTiff = nullptr;
        throw;
    }
}

namespace {

// The channel colours of an ImageJ hyperstack: ImageJ (and tifffile) store each channel's LUT in
// the IJMetadata tag (50839: a header "IJIJ" or "JIJI" by byte order, then (type, count) pairs;
// the entries' sizes in IJMetadataByteCounts, 50838); a LUT is 768 bytes (256 R, G, B), and the
// channel's colour is its brightest entry. Empty if the tags are absent or do not add up.
std::vector<std::array<uint8_t, 3>> imageJLutColours(TIFF* t) {
    // libtiff keeps these private tags as anonymous fields of the type the file gave them: read
    // them only as the types assumed here (a SHORT 50838 read as LONG would read past it).
    const TIFFField* fc = TIFFFindField(t, 50838, TIFF_ANY);
    const TIFFField* fd = TIFFFindField(t, 50839, TIFF_ANY);
    if (!fc || !fd || TIFFFieldDataType(fc) != TIFF_LONG ||
        !(TIFFFieldDataType(fd) == TIFF_BYTE || TIFFFieldDataType(fd) == TIFF_UNDEFINED) ||
        !TIFFFieldPassCount(fc) || !TIFFFieldPassCount(fd) ||
        TIFFFieldReadCount(fc) != TIFF_VARIABLE2 || TIFFFieldReadCount(fd) != TIFF_VARIABLE2)
        return {};
    uint32_t nCounts = 0, nData = 0;
    const uint32_t* counts = nullptr;
    const uint8_t* data = nullptr;
    if (!TIFFGetField(t, 50838, &nCounts, &counts) || !counts ||
        !TIFFGetField(t, 50839, &nData, &data) || !data || nCounts < 1 || counts[0] < 4 ||
        counts[0] > nData)
        return {};
    const bool big = std::memcmp(data, "IJIJ", 4) == 0;
    if (!big && std::memcmp(data, "JIJI", 4) != 0) return {};
    auto u32 = [&](size_t at) {
        const uint8_t* q = data + at;
        return big ? uint32_t(q[0]) << 24 | uint32_t(q[1]) << 16 | uint32_t(q[2]) << 8 | q[3]
                   : uint32_t(q[3]) << 24 | uint32_t(q[2]) << 16 | uint32_t(q[1]) << 8 | q[0];
    };
    std::vector<std::array<uint8_t, 3>> colours;
    uint64_t offset = counts[0];
    uint32_t entry = 1;  // counts[entry] is the size of the next entry
    for (size_t h = 4; h + 8 <= counts[0]; h += 8) {
        const uint32_t type = u32(h), n = u32(h + 4);
        for (uint32_t i = 0; i < n; ++i, ++entry) {
            if (entry >= nCounts || offset + counts[entry] > nData) return {};
            if (type == 0x6c757473 && counts[entry] == 768) {  // "luts"
                const uint8_t* lut = data + offset;
                colours.push_back({lut[255], lut[511], lut[767]});
            }
            offset += counts[entry];
        }
    }
    return colours;
}

}  // namespace

void TiffReader::scanPages(const ReaderOptions& options) {
    TIFF* t = static_cast<TIFF*>(mTiff);
    const fs::path& path = mPath;
    PageLayout first;
    std::string description;
    std::vector<std::array<uint8_t, 3>> lutColours;  // ImageJ's, of the first page
    uint32_t dir = 0;
    do {
        if (!reducedResolution(t)) {
            const PageLayout p = probePage(t, path);
            if (mPages.empty()) {
                first = p;
                mInfo.spacing = tiffSpacing(t, path).value_or(mInfo.spacing);
                char* desc = nullptr;
                if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc) description = desc;
                lutColours = imageJLutColours(t);
            } else if (!(p.slice == first.slice) || p.spp != first.spp) {
                fail<FormatError>(path, "page {} is {}x{} {} ({} samples), page 0 is {}x{} {} ({})",
                                  mPages.size(), p.slice.width, p.slice.height,
                                  scalarTypeName(p.slice.type), p.spp, first.slice.width,
                                  first.slice.height, scalarTypeName(first.slice.type), first.spp);
            }
            mRegions = mRegions && p.regions;
            mPages.push_back(dir);
        }
        ++dir;
        tLastError.clear();
    } while (TIFFReadDirectory(t));
    if (!tLastError.empty())
        fail<FormatError>(path, "corrupt TIFF directory {}: {}", dir, tLastError);
    mCurrent = dir - 1;
    if (mPages.empty()) fail<FormatError>(path, "TIFF has no full-resolution page");
    const int64_t pages = int64_t(mPages.size());
    mSpp = first.spp;
    // Which page holds channel c of slice z at time t: a plain stack is a page per z.
    TiffStackLayout layout;
    layout.z = pages;
    if (auto l = tiffStackLayout(path, description, pages, first.spp, first.slice.width,
                                 first.slice.height))
        layout = *l;
    const bool eightBit = first.slice.type == ScalarType::UInt8;
    FileChannels fc;
    if (layout.c > 1) {
        fc = fileChannels(path, layout.c, false, eightBit);
        for (size_t k = 0; k < fc.all.size() && k < layout.names.size(); ++k) {
            if (!layout.names[k].empty()) fc.all[k].name = layout.names[k];
            if (layout.colours[k]) fc.all[k].colour = *layout.colours[k];
        }
        // An ImageJ hyperstack's LUTs, one per channel, colour its channels.
        if (layout.kind == "ImageJ hyperstack" && lutColours.size() == fc.all.size())
            for (size_t k = 0; k < fc.all.size(); ++k) fc.all[k].colour = lutColours[k];
    } else {
        fc = fileChannels(path, first.spp, first.photometric == PHOTOMETRIC_RGB, eightBit);
    }
    const std::vector<int> keep = applyChannels(path, options, fc, mInfo);
    std::vector<int> pageChannels{0};
    if (layout.c > 1) {
        pageChannels = keep;
        mKeep = {0};
    } else {
        mKeep = keep;
    }
    int64_t time = 0;
    if (options.time) {
        time = *options.time;
        if (time < 0 || time >= layout.t)
            fail<ValueError>(path, "`time` {} out of range: the file has {} time point(s) (0..{})",
                             time, layout.t, layout.t - 1);
    } else if (layout.t > 1) {
        fail<FormatError>(path, "{}: {} time points, choose one with `time` T (0..{})",
                          layout.found, layout.t, layout.t - 1);
    }
    mPagesPerZ = pageChannels.size();
    for (int64_t z = 0; z < layout.z; ++z)
        for (int c : pageChannels) {
            const int64_t pg = layout.page(c, z, time);
            if (pg < 0 || pg >= pages)
                fail<FormatError>(path, "{}: channel {} slice {} time {} is page {} of {}",
                                  layout.found, c, z, time, pg, pages);
            mPlanes.push_back(mPages[size_t(pg)]);
        }
    if (layout.spacingMm) mInfo.spacing = *layout.spacingMm;
    mInfo.dims = {first.slice.width, first.slice.height, layout.z};
    mInfo.type = first.slice.type;
    mInfo.format = layout.kind == "OME-TIFF" ? "ome-tiff" : "tiff";
}

TiffReader::~TiffReader() {
    if (mTiff) TIFFClose(static_cast<TIFF*>(mTiff));
}

void TiffReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    if (count > 0) readPages({{0, 0, z0}, {mInfo.dims.x, mInfo.dims.y, z0 + count}}, dst);
}

void TiffReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    if (!mRegions) return SourceReader::readRegion(box, dst);
    VOXWALL_CHECK((!box.empty() && Box3i{{0, 0, 0}, mInfo.dims}.contains(box)));
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * mInfo.sliceBytes() / mInfo.sliceSamples());
    readPages(box, dst);
}

void TiffReader::readPages(const Box3i& box, std::span<std::byte> dst) {
    TIFF* t = static_cast<TIFF*>(mTiff);
    const size_t channels = size_t(mInfo.channelCount());
    const size_t slice = size_t(box.size().x * box.size().y) * channels * scalarBytes(mInfo.type);
    const PageRect r{size_t(box.lo.x), size_t(box.lo.y), size_t(box.hi.x), size_t(box.hi.y)};
    for (int64_t z = box.lo.z; z < box.hi.z; ++z) {
        const auto part = dst.subspan(size_t(z - box.lo.z) * slice, slice);
        for (size_t j = 0; j < mPagesPerZ; ++j) {
            const int64_t want = mPlanes[size_t(z) * mPagesPerZ + j];
            tLastError.clear();
            // The next page is one TIFFReadDirectory away; anything else is a (slower) seek.
            const bool ok = want == mCurrent + 1 ? TIFFReadDirectory(t) == 1
                                                 : TIFFSetDirectory(t, tdir_t(want)) == 1;
            if (!ok) fail<FormatError>(mPath, "cannot read TIFF page {}: {}", want, lastError());
            mCurrent = want;
            const PageLayout p = probePage(t, mPath);
            if (p.spp != mSpp || p.slice.width != mInfo.dims.x || p.slice.height != mInfo.dims.y ||
                p.slice.type != mInfo.type)
                fail<FormatError>(mPath, "TIFF page {} changed since it was first read", want);
            decodePage(t, mPath, p, mKeep, r, part, channels, mPagesPerZ > 1 ? j : 0);
        }
    }
}

namespace {
// A single-page slice file's channels, as ReaderOptions chooses them.
std::vector<int> sliceChannels(const fs::path& file, const ReaderOptions& options,
                               const PageLayout& p, SliceLayout& l) {
    return applyChannels(file, options,
                         fileChannels(file, p.spp, p.photometric == PHOTOMETRIC_RGB,
                                      p.slice.type == ScalarType::UInt8),
                         l);
}

// Probes a slice file for decoding: its page, and the channels kept (checked against the layout
// every slice of the stack shares).
std::vector<int> checkedSlice(TIFF* t, const fs::path& file, const ReaderOptions& options,
                              const SliceLayout& layout, PageLayout& p) {
    p = probePage(t, file);
    SliceLayout l = p.slice;
    std::vector<int> keep = sliceChannels(file, options, p, l);
    if (!(l == layout))
        fail<FormatError>(file, "slice is {}x{} {} ({} channels), the others are {}x{} {} ({})",
                          l.width, l.height, scalarTypeName(l.type), l.channels.size(),
                          layout.width, layout.height, scalarTypeName(layout.type),
                          layout.channels.size());
    return keep;
}
}  // namespace

SliceLayout TiffSliceCodec::probe(const fs::path& file) {
    TiffCloser c{openTiff(file)};
    const PageLayout p = probePage(c.t, file);
    SliceLayout l = p.slice;
    sliceChannels(file, mOptions, p, l);
    if (TIFFNumberOfDirectories(c.t) > 1)
        fail<FormatError>(file, "has {} pages; in a folder of TIFF slices each file holds one page",
                          TIFFNumberOfDirectories(c.t));
    l.spacing = tiffSpacing(c.t, file, !std::exchange(mProbed, true));  // said once a stack
    mRegions = mRegions && p.regions;
    return l;
}

void TiffSliceCodec::decode(const fs::path& file, const SliceLayout& layout,
                            std::span<std::byte> dst) {
    TiffCloser c{openTiff(file)};
    PageLayout p;
    const std::vector<int> keep = checkedSlice(c.t, file, mOptions, layout, p);
    decodePage(c.t, file, p, keep, wholePage(p), dst, keep.size(), 0);
}

void TiffSliceCodec::decodeRegion(const fs::path& file, const SliceLayout& layout,
                                  const Box3i& rect, std::span<std::byte> dst) {
    TiffCloser c{openTiff(file)};
    PageLayout p;
    const std::vector<int> keep = checkedSlice(c.t, file, mOptions, layout, p);
    decodePage(c.t, file, p, keep,
               {size_t(rect.lo.x), size_t(rect.lo.y), size_t(rect.hi.x), size_t(rect.hi.y)}, dst,
               keep.size(), 0);
}

}  // namespace voxwall::io
