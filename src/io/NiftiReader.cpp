// NiftiReader.cpp — NIfTI-1 (348-byte) and NIfTI-2 (540-byte) headers, per the NIfTI specs.
#include "voxwall/io/NiftiReader.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "ChannelCopy.h"
#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/Log.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

struct Header {
    int version = 1;
    bool swap = false;
    int datatype = 0;
    int64_t dim[8]{};
    double pixdim[8]{};
    double voxOffset = 0;
    double sclSlope = 0, sclInter = 0;
    int xyzUnits = 0;
    std::string magic;
};

template <class T>
T get(const std::byte* p, bool swap) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    if (swap) {
        auto* b = reinterpret_cast<std::byte*>(&v);
        std::reverse(b, b + sizeof(T));
    }
    return v;
}

Header parseHeader(const fs::path& path, GzipStream& in) {
    std::byte buf[540]{};
    const size_t got = in.readSome(std::span(buf, 348));
    if (got < 348) fail<FormatError>(path, "truncated NIfTI header ({} of 348 bytes)", got);
    Header h;
    const int32_t sz = get<int32_t>(buf, false);
    if (sz == 348 || sz == 540) {
        h.swap = false;
    } else if (int32_t(__builtin_bswap32(uint32_t(sz))) == 348 ||
               int32_t(__builtin_bswap32(uint32_t(sz))) == 540) {
        h.swap = true;
    } else {
        fail<FormatError>(path, "not a NIfTI file (sizeof_hdr is {}, expected 348 or 540)", sz);
    }
    const int32_t size = h.swap ? int32_t(__builtin_bswap32(uint32_t(sz))) : sz;
    const bool s = h.swap;
    if (size == 348) {
        h.version = 1;
        h.magic.assign(reinterpret_cast<const char*>(buf + 344), 3);
        if (h.magic != "n+1" && h.magic != "ni1")
            fail<FormatError>(
                path, "NIfTI-1 header without 'n+1'/'ni1' magic (ANALYZE 7.5 is not supported)");
        for (int i = 0; i < 8; ++i) h.dim[i] = get<int16_t>(buf + 40 + 2 * i, s);
        h.datatype = get<int16_t>(buf + 70, s);
        for (int i = 0; i < 8; ++i) h.pixdim[i] = get<float>(buf + 76 + 4 * i, s);
        h.voxOffset = get<float>(buf + 108, s);
        h.sclSlope = get<float>(buf + 112, s);
        h.sclInter = get<float>(buf + 116, s);
        h.xyzUnits = int(uint8_t(buf[123])) & 0x07;
    } else {
        const size_t more = in.readSome(std::span(buf + 348, 540 - 348));
        if (more < 540 - 348)
            fail<FormatError>(path, "truncated NIfTI-2 header ({} of 540 bytes)", 348 + more);
        h.version = 2;
        h.magic.assign(reinterpret_cast<const char*>(buf + 4), 3);
        if (h.magic != "n+2" && h.magic != "ni2")
            fail<FormatError>(path, "NIfTI-2 header without 'n+2'/'ni2' magic");
        h.datatype = get<int16_t>(buf + 12, s);
        for (int i = 0; i < 8; ++i) h.dim[i] = get<int64_t>(buf + 16 + 8 * i, s);
        for (int i = 0; i < 8; ++i) h.pixdim[i] = get<double>(buf + 104 + 8 * i, s);
        h.voxOffset = double(get<int64_t>(buf + 168, s));
        h.sclSlope = get<double>(buf + 176, s);
        h.sclInter = get<double>(buf + 184, s);
        h.xyzUnits = get<int32_t>(buf + 500, s) & 0x07;
    }
    return h;
}

// NIfTI datatype codes (nifti1.h DT_*).
struct TypeInfo {
    ScalarType type;
    int channels;
};
std::optional<TypeInfo> mapDatatype(int code) {
    switch (code) {
        case 2:
            return TypeInfo{ScalarType::UInt8, 1};
        case 4:
            return TypeInfo{ScalarType::Int16, 1};
        case 8:
            return TypeInfo{ScalarType::Int32, 1};
        case 16:
            return TypeInfo{ScalarType::Float32, 1};
        case 64:
            return TypeInfo{ScalarType::Float64, 1};
        case 256:
            return TypeInfo{ScalarType::Int8, 1};
        case 512:
            return TypeInfo{ScalarType::UInt16, 1};
        case 768:
            return TypeInfo{ScalarType::UInt32, 1};
        case 128:
            return TypeInfo{ScalarType::UInt8, 3};  // RGB24
        case 2304:
            return TypeInfo{ScalarType::UInt8, 4};  // RGBA32
        default:
            return std::nullopt;
    }
}

const char* datatypeName(int code) {
    switch (code) {
        case 1:
            return "binary";
        case 32:
            return "complex64";
        case 1024:
            return "int64";
        case 1280:
            return "uint64";
        case 1536:
            return "float128";
        case 1792:
            return "complex128";
        case 2048:
            return "complex256";
        default:
            return "unknown";
    }
}

bool endsWith(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The .img (or .img.gz) beside a .hdr (or .hdr.gz).
fs::path pairedImage(const fs::path& hdr) {
    std::string s = hdr.string();
    const bool gz = endsWith(s, ".gz");
    if (gz) s.resize(s.size() - 3);
    s.resize(s.size() - 4);
    for (const char* ext : {".img", ".img.gz", ".IMG"}) {
        fs::path p = s + ext;
        std::error_code ec;
        if (fs::exists(p, ec)) return p;
    }
    return s + ".img";
}

}  // namespace

bool NiftiReader::looksLike(const fs::path& path) {
    try {
        GzipStream in(path);
        std::byte buf[348];
        if (in.readSome(buf) < 348) return false;
        const int32_t sz = get<int32_t>(buf, false);
        const int32_t sw = int32_t(__builtin_bswap32(uint32_t(sz)));
        if (sz == 348 || sw == 348)
            return std::memcmp(buf + 344, "n+1", 3) == 0 || std::memcmp(buf + 344, "ni1", 3) == 0;
        if (sz == 540 || sw == 540)
            return std::memcmp(buf + 4, "n+2", 3) == 0 || std::memcmp(buf + 4, "ni2", 3) == 0;
    } catch (const Error&) {
    }
    return false;
}

NiftiReader::NiftiReader(const fs::path& input, const ReaderOptions& options)
    : StreamedReader(input) {
    fs::path hdrPath = input;
    {
        std::string s = input.string();
        const std::string base = endsWith(s, ".gz") ? s.substr(0, s.size() - 3) : s;
        if (endsWith(base, ".img")) {  // given the data half of a pair: read the header beside it
            fs::path h = base.substr(0, base.size() - 4) + ".hdr";
            std::error_code ec;
            if (!fs::exists(h, ec)) h = base.substr(0, base.size() - 4) + ".hdr.gz";
            if (!fs::exists(h, ec)) fail<IoError>(input, "NIfTI image without its .hdr header");
            hdrPath = h;
            mPath = h;
        }
    }
    auto header = std::make_unique<GzipStream>(hdrPath);
    const Header h = parseHeader(hdrPath, *header);
    mSwap = h.swap;
    const bool pair = h.magic == "ni1" || h.magic == "ni2";
    const auto ti = mapDatatype(h.datatype);
    if (!ti)
        fail<FormatError>(mPath, "unsupported NIfTI datatype {} ({})", h.datatype,
                          datatypeName(h.datatype));
    const int64_t ndim = h.dim[0];
    if (ndim < 1 || ndim > 7) fail<FormatError>(mPath, "invalid dim[0] = {} (must be 1..7)", ndim);
    int64_t d[8];
    for (int i = 1; i < 8; ++i) {
        d[i] = i <= ndim ? h.dim[i] : 1;
        if (d[i] <= 0) fail<FormatError>(mPath, "invalid dim[{}] = {}", i, d[i]);
    }
    // Bounded before any product: each axis and the voxel count of one volume (checkDims), then
    // the count of volumes and the bytes of all of them without wrapping.
    const int64_t voxels = checkDims(mPath, {d[1], d[2], d[3]});
    int64_t volumes = 1;
    for (int i = 4; i < 8; ++i) {
        const auto v = mulChecked(volumes, d[i]);
        if (!v || *v > kMaxVoxels / voxels)
            fail<FormatError>(mPath, "dims {}x{}x{}x{}x{}x{}x{} hold more than {} voxels", d[1],
                              d[2], d[3], d[4], d[5], d[6], d[7], kMaxVoxels);
        volumes = *v;
    }
    // dim[5] holds the components of vector data: channels, one whole 4D series after another.
    const int64_t planes = d[5], stored = volumes;  // stored: every volume of every channel
    if (planes > 1) {
        if (ti->channels > 1)
            fail<FormatError>(mPath, "{} data with {} components in dim[5] is not supported",
                              datatypeName(h.datatype), planes);
        if (d[6] * d[7] > 1)
            fail<FormatError>(
                mPath,
                "dims {}x{}x{}x{}x{}x{}x{}: channels in dim[5] with dim[6..7] above 1 "
                "are not supported",
                d[1], d[2], d[3], d[4], d[5], d[6], d[7]);
        volumes = d[4];
    }
    int64_t volume = 0;
    if (options.volume) {
        volume = *options.volume;
        if (volume < 0 || volume >= volumes)
            fail<ValueError>(mPath, "`volume` {} out of range: the file has {} volume(s) (0..{})",
                             volume, volumes, volumes - 1);
    } else if (volumes > 1) {
        fail<FormatError>(mPath, "4D data with {} volumes: choose one with `volume` N (0..{})",
                          volumes, volumes - 1);
    }
    mChannels = ti->channels;
    mPlanar = planes > 1;
    mKeep = applyChannels(
        mPath, options,
        fileChannels(mPath, mPlanar ? planes : mChannels, !mPlanar, ti->type == ScalarType::UInt8),
        mInfo);
    mInfo.dims = {d[1], d[2], d[3]};
    mInfo.type = ti->type;
    mInfo.format = h.version == 1 ? "nifti1" : "nifti2";
    const double unit = h.xyzUnits == 1   ? 1000.0
                        : h.xyzUnits == 3 ? 0.001
                                          : 1.0;  // metres, microns
    for (int i = 0; i < 3; ++i) {
        const double p = h.pixdim[i + 1];
        const std::string field = fmt::format("pixdim[{}]", i + 1);
        // Writers leave pixdim 0 (or NaN) where they know no size: the documented default,
        // said; a negative one is its magnitude, said too.
        mInfo.spacing[size_t(i)] =
            std::isfinite(p) && p != 0
                ? statedSize(mPath, field, "xyz"[i], p) * unit
                : unknownSize(mPath, fmt::format("{} = {}", field, p), "xyz"[i]);
    }
    // scl_slope 0 (or not finite) means "no scaling" per the spec.
    if (std::isfinite(h.sclSlope) && h.sclSlope != 0.0) {
        mInfo.slope = h.sclSlope;
        mInfo.intercept = std::isfinite(h.sclInter) ? h.sclInter : 0.0;
    }
    const int64_t voxelBytes = int64_t(scalarBytes(mInfo.type)) * mChannels;
    const uint64_t volumeBytes = uint64_t(checkedBytes(mPath, voxels, voxelBytes));
    const uint64_t allBytes = uint64_t(checkedBytes(mPath, voxels * stored, voxelBytes));
    if (!(h.voxOffset >= 0) || h.voxOffset > 1e18)
        fail<FormatError>(mPath, "invalid vox_offset {}", h.voxOffset);
    const uint64_t voxOffset =
        pair ? uint64_t(h.voxOffset)
             : std::max<uint64_t>(uint64_t(h.voxOffset), h.version == 1 ? 348 : 540);
    mDataOffset = voxOffset + uint64_t(volume) * volumeBytes;  // < voxOffset + allBytes
    // Channel c of volume t (dim[5] channels) starts (c * dim[4] + t) volumes in.
    const uint64_t needed = voxOffset + allBytes;  // both below 2^60 + 2^63: no wrap
    if (pair) {
        const fs::path img = pairedImage(hdrPath);
        header.reset();
        const bool gz = endsWith(img.string(), ".gz");
        mData = std::make_unique<GzipStream>(img, 0,
                                             gz ? GzipStream::Mode::Gzip : GzipStream::Mode::Raw);
    } else {
        mData = std::move(header);
    }
    if (mPlanar) {
        // One stream per channel read, each going forward through its own part of the file.
        for (size_t j = 0; j < mKeep.size(); ++j) {
            mPlaneOffset.push_back(
                voxOffset + (uint64_t(mKeep[j]) * uint64_t(d[4]) + uint64_t(volume)) * volumeBytes);
            if (j > 0)
                mPlanes.push_back(std::make_unique<GzipStream>(
                    mData->path(), 0,
                    mData->compressed() ? GzipStream::Mode::Gzip : GzipStream::Mode::Raw));
        }
    }
    // Sizes the file cannot hold are caught now, before anything is allocated for them: an
    // uncompressed file by its size, a gzipped one by the most its size can inflate to (the
    // exact length shows only when the stream ends).
    const uint64_t holds = mData->maxSize();
    if (holds < needed)
        fail<FormatError>(
            mData->path(),
            "truncated: header says {} data bytes from offset {}, the file {} {} bytes",
            needed - voxOffset, voxOffset, mData->compressed() ? "can inflate to at most" : "has",
            holds);
}

void NiftiReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    if (!mPlanar) return StreamedReader::readSlices(z0, count, dst);
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    const size_t bytes = scalarBytes(mInfo.type), samples = size_t(mInfo.sliceSamples());
    if (mKeep.size() == 1) {
        const int keep0 = 0;
        readChannelSlices(*mData, mPlaneOffset[0] + uint64_t(z0) * samples * bytes, samples, bytes,
                          1, std::span(&keep0, 1), count, dst, mPixels);
    } else {
        const size_t c = mKeep.size(), plane = samples * bytes;
        const int keep0 = 0;
        mPixels.resize(plane);
        for (int64_t i = 0; i < count; ++i)
            for (size_t j = 0; j < c; ++j) {
                GzipStream& in = j == 0 ? *mData : *mPlanes[j - 1];
                in.seek(mPlaneOffset[j] + uint64_t(z0 + i) * plane);
                in.read(mPixels.span());
                copyChannels(mPixels.data(), 1, std::span(&keep0, 1), samples, bytes,
                             dst.data() + size_t(i) * c * plane, c, j);
            }
    }
    if (mSwap) byteSwap(dst, bytes);
}

bool NiftiReader::readsRegions() const {
    if (!StreamedReader::readsRegions()) return false;
    for (const auto& p : mPlanes)
        if (p->compressed()) return false;
    return true;
}

void NiftiReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    if (!mPlanar || !readsRegions()) return StreamedReader::readRegion(box, dst);
    const size_t bytes = scalarBytes(mInfo.type);
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * mKeep.size() * bytes);
    // Each channel is a series of its own: its samples go to every c-th place of dst.
    const size_t c = mKeep.size();
    const int keep0 = 0;
    forEachRegionRun(mInfo.dims, box, false, [&](uint64_t at, uint64_t n, uint64_t out) {
        mPixels.resize(std::max(mPixels.size(), size_t(n) * bytes));
        for (size_t j = 0; j < c; ++j) {
            GzipStream& in = j == 0 ? *mData : *mPlanes[j - 1];
            in.seek(mPlaneOffset[j] + at * bytes);
            in.read(mPixels.span().first(size_t(n) * bytes));
            copyChannels(mPixels.data(), 1, std::span(&keep0, 1), size_t(n), bytes,
                         dst.data() + out * c * bytes, c, j);
        }
    });
    if (mSwap) byteSwap(dst, bytes);
}

}  // namespace voxwall::io
