// TiffReader.cpp — libtiff decoding of strips and tiles, with its error handler redirected into
// our exceptions (libtiff would print to stderr and carry on otherwise).
#include "voxwall/io/TiffReader.h"

#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstring>
#include <fstream>
#include <mutex>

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
};

// Voxel size, where the file records one: ImageJ stacks (pixels per ImageJ unit, "spacing=" for
// z, in ImageJ's unit, usually microns), or a centimetre ResolutionUnit (converted to mm). Inch
// resolutions are left alone: they are nearly always display DPI, not voxel sizes.
std::optional<std::array<double, 3>> tiffSpacing(TIFF* t) {
    float xr = 0, yr = 0;
    uint16_t unit = RESUNIT_INCH;
    TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &unit);
    const bool haveRes = TIFFGetField(t, TIFFTAG_XRESOLUTION, &xr) &&
                         TIFFGetField(t, TIFFTAG_YRESOLUTION, &yr) && xr > 0 && yr > 0;
    char* desc = nullptr;
    if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc &&
        std::string_view(desc).rfind("ImageJ=", 0) == 0) {
        const std::string d(desc);
        double z = 1.0;
        const size_t at = d.find("\nspacing=");
        if (at != std::string::npos) z = std::strtod(d.c_str() + at + 9, nullptr);
        if (!(z > 0)) z = 1.0;
        if (haveRes) return std::array<double, 3>{1.0 / xr, 1.0 / yr, z};
        return std::array<double, 3>{1.0, 1.0, z};
    }
    if (haveRes && unit == RESUNIT_CENTIMETER)
        return std::array<double, 3>{10.0 / xr, 10.0 / yr, 1.0};
    return std::nullopt;
}

PageLayout probePage(TIFF* t, const fs::path& path, int channel) {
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
    if (p.spp > 1) {
        if (channel < 0)
            fail<FormatError>(path,
                              "RGB/multi-channel TIFF ({} samples per pixel): choose one with "
                              "--channel N (0..{})",
                              p.spp, p.spp - 1);
        if (channel >= p.spp)
            fail<ValueError>(path, "--channel {} out of range (0..{})", channel, p.spp - 1);
    }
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
    return p;
}

// Copies channel `ch` of `n` interleaved samples of `bytes` bytes.
void pickChannel(const std::byte* src, std::byte* dst, size_t n, size_t spp, size_t ch,
                 size_t bytes) {
    if (spp == 1) {
        std::memcpy(dst, src, n * bytes);
        return;
    }
    for (size_t i = 0; i < n; ++i)
        std::memcpy(dst + i * bytes, src + (i * spp + ch) * bytes, bytes);
}

void decodePage(TIFF* t, const fs::path& path, const PageLayout& p, int channel,
                std::span<std::byte> dst) {
    const size_t bytes = scalarBytes(p.slice.type);
    const size_t w = size_t(p.slice.width), h = size_t(p.slice.height);
    VOXWALL_CHECK(dst.size() == w * h * bytes);
    const bool separate = p.planar == PLANARCONFIG_SEPARATE && p.spp > 1;
    const size_t spp = separate ? 1 : p.spp;  // samples interleaved in what we read
    const uint16_t plane = separate ? uint16_t(channel) : 0;
    const size_t ch = separate ? 0 : size_t(std::max(channel, 0));
    tLastError.clear();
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
        for (uint32_t y0 = 0; y0 < h; y0 += th)
            for (uint32_t x0 = 0; x0 < w; x0 += tw) {
                const ttile_t idx = TIFFComputeTile(t, x0, y0, 0, plane);
                if (TIFFReadEncodedTile(t, idx, tile.data(), tmsize_t(tile.size())) < 0)
                    fail<FormatError>(path, "corrupt or truncated TIFF tile {}: {}", idx,
                                      lastError());
                const size_t cw = std::min<size_t>(tw, w - x0), chh = std::min<size_t>(th, h - y0);
                for (size_t y = 0; y < chh; ++y)
                    pickChannel(tile.data() + y * tw * spp * bytes,
                                dst.data() + ((y0 + y) * w + x0) * bytes, cw, spp, ch, bytes);
            }
    } else {
        uint32_t rps = 0;
        TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rps);
        rps = std::min<uint32_t>(std::max<uint32_t>(rps, 1), uint32_t(h));
        LazyBuffer strip(size_t(rps) * w * spp * bytes);  // filled only as it decodes
        for (uint32_t y0 = 0; y0 < h; y0 += rps) {
            const tstrip_t idx = TIFFComputeStrip(t, y0, plane);
            const size_t rows = std::min<size_t>(rps, h - y0);
            const tmsize_t want = tmsize_t(rows * w * spp * bytes);
            const tmsize_t got = TIFFReadEncodedStrip(t, idx, strip.data(), want);
            if (got < want)
                fail<FormatError>(path, "corrupt or truncated TIFF strip {}: {}", idx,
                                  got < 0 ? lastError() : fmt::format("{} of {} bytes", got, want));
            for (size_t y = 0; y < rows; ++y)
                pickChannel(strip.data() + y * w * spp * bytes, dst.data() + (y0 + y) * w * bytes,
                            w, spp, ch, bytes);
        }
    }
    if (p.photometric == PHOTOMETRIC_MINISWHITE) {
        // 0 is white: invert unsigned data so that bright stays bright.
        if (p.slice.type == ScalarType::UInt8)
            for (auto& b : dst) b = std::byte(255 - uint8_t(b));
        else if (p.slice.type == ScalarType::UInt16)
            for (size_t i = 0; i < w * h; ++i) {
                uint16_t v;
                std::memcpy(&v, dst.data() + 2 * i, 2);
                v = uint16_t(65535 - v);
                std::memcpy(dst.data() + 2 * i, &v, 2);
            }
    }
}

bool reducedResolution(TIFF* t) {
    uint32_t sub = 0;
    return TIFFGetField(t, TIFFTAG_SUBFILETYPE, &sub) && (sub & FILETYPE_REDUCEDIMAGE);
}

}  // namespace

bool TiffReader::looksLike(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;  // a FIFO would block the open
    std::ifstream f(path, std::ios::binary);
    unsigned char m[4]{};
    f.read(reinterpret_cast<char*>(m), 4);
    if (f.gcount() != 4) return false;
    const bool ii = m[0] == 'I' && m[1] == 'I' && (m[2] == 42 || m[2] == 43) && m[3] == 0;
    const bool mm = m[0] == 'M' && m[1] == 'M' && m[2] == 0 && (m[3] == 42 || m[3] == 43);
    return ii || mm;
}

TiffReader::TiffReader(const fs::path& path, const ReaderOptions& options)
    : mPath(path), mChannel(options.channels.size() == 1 ? options.channels[0] : -1) {
    TIFF* t = openTiff(path);
    mTiff = t;
    try {
        scanPages();
    } catch (...) {
        TIFFClose(t);  // the destructor does not run for a constructor that throws
        mTiff = nullptr;
        throw;
    }
}

void TiffReader::scanPages() {
    TIFF* t = static_cast<TIFF*>(mTiff);
    const fs::path& path = mPath;
    PageLayout first;
    uint32_t dir = 0;
    do {
        if (!reducedResolution(t)) {
            const PageLayout p = probePage(t, path, mChannel);
            if (mPages.empty()) {
                first = p;
                mInfo.spacing = tiffSpacing(t).value_or(mInfo.spacing);
            } else if (!(p.slice == first.slice)) {
                fail<FormatError>(path, "page {} is {}x{} {}, page 0 is {}x{} {}", mPages.size(),
                                  p.slice.width, p.slice.height, scalarTypeName(p.slice.type),
                                  first.slice.width, first.slice.height,
                                  scalarTypeName(first.slice.type));
            }
            mPages.push_back(dir);
        }
        ++dir;
        tLastError.clear();
    } while (TIFFReadDirectory(t));
    if (!tLastError.empty())
        fail<FormatError>(path, "corrupt TIFF directory {}: {}", dir, tLastError);
    mCurrent = dir - 1;
    if (mPages.empty()) fail<FormatError>(path, "TIFF has no full-resolution page");
    mInfo.dims = {first.slice.width, first.slice.height, int64_t(mPages.size())};
    mInfo.type = first.slice.type;
    mInfo.format = "tiff";
}

TiffReader::~TiffReader() {
    if (mTiff) TIFFClose(static_cast<TIFF*>(mTiff));
}

void TiffReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    TIFF* t = static_cast<TIFF*>(mTiff);
    for (int64_t i = 0; i < count; ++i) {
        const int64_t want = mPages[size_t(z0 + i)];
        tLastError.clear();
        // The next page is one TIFFReadDirectory away; anything else is a (slower) seek.
        const bool ok = want == mCurrent + 1 ? TIFFReadDirectory(t) == 1
                                             : TIFFSetDirectory(t, tdir_t(want)) == 1;
        if (!ok) fail<FormatError>(mPath, "cannot read TIFF page {}: {}", want, lastError());
        mCurrent = want;
        const PageLayout p = probePage(t, mPath, mChannel);
        decodePage(t, mPath, p, mChannel,
                   dst.subspan(size_t(i) * mInfo.sliceBytes(), mInfo.sliceBytes()));
    }
}

SliceLayout TiffSliceCodec::probe(const fs::path& file) {
    TiffCloser c{openTiff(file)};
    SliceLayout l = probePage(c.t, file, mChannel).slice;
    if (TIFFNumberOfDirectories(c.t) > 1)
        fail<FormatError>(file, "has {} pages; in a folder of TIFF slices each file holds one page",
                          TIFFNumberOfDirectories(c.t));
    l.spacing = tiffSpacing(c.t);
    return l;
}

void TiffSliceCodec::decode(const fs::path& file, const SliceLayout& layout,
                            std::span<std::byte> dst) {
    TiffCloser c{openTiff(file)};
    const PageLayout p = probePage(c.t, file, mChannel);
    if (!(p.slice == layout))
        fail<FormatError>(file, "slice is {}x{} {}, the others are {}x{} {}", p.slice.width,
                          p.slice.height, scalarTypeName(p.slice.type), layout.width, layout.height,
                          scalarTypeName(layout.type));
    decodePage(c.t, file, p, mChannel, dst);
}

}  // namespace voxwall::io
