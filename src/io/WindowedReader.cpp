// WindowedReader.cpp — pass-through or windowed mapping of source samples to uint8/uint16.
#include "voxwall/io/WindowedReader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

namespace {

template <class T>
T load(const std::byte* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
}

// Calls f(double rawValue) for each sample of a slice of the given type.
template <class F>
void forEachSample(ScalarType type, std::span<const std::byte> data, F&& f) {
    const size_t n = data.size() / scalarBytes(type);
    const std::byte* p = data.data();
    withScalarType(type, [&](auto t) {
        using T = decltype(t);
        for (size_t i = 0; i < n; ++i) f(double(load<T>(p + i * sizeof(T))));
    });
}

bool isInteger(ScalarType t) {
    return t != ScalarType::Float32 && t != ScalarType::Float64;
}

// Where v lies in [lo, hi], as a fraction clamped to [0, 1] (NaN to 0). Computed on halves:
// hi - lo of finite doubles near +-1e308 overflows to inf, and inf/inf is NaN, whose conversion
// to an integer is undefined; halved, every difference of finite values stays finite.
double fraction(double v, double lo, double hi) {
    const double range = 0.5 * hi - 0.5 * lo;
    if (!(range > 0)) return 0.0;
    const double t = (0.5 * v - 0.5 * lo) / range;
    return std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
}

// lo + t * (hi - lo) without forming hi - lo.
double lerp(double lo, double hi, double t) {
    return std::clamp(lo * (1.0 - t) + hi * t, lo, hi);
}

// Pieces of `box` of at most `maxBytes` source bytes each (whole rows, at least one), in order.
std::vector<Box3i> pieces(const Box3i& box, uint64_t rowBytes, uint64_t maxBytes) {
    std::vector<Box3i> out;
    const int64_t rows = std::max<int64_t>(1, int64_t(maxBytes / std::max<uint64_t>(rowBytes, 1)));
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; y += rows)
            out.push_back({{box.lo.x, y, z}, {box.hi.x, std::min(box.hi.y, y + rows), z + 1}});
    return out;
}

// Calls f(samples) on every piece of the source in order: whole slices, or pieces of at most
// kPieceBytes where the source reads regions.
template <class F>
void forEachPiece(SourceReader& source, LazyBuffer& buf, F&& f) {
    const SourceInfo& si = source.info();
    if (!source.readsRegions()) {
        buf.resize(si.sliceBytes());
        for (int64_t z = 0; z < si.dims.z; ++z) {
            source.readSlices(z, 1, buf.span());
            f(std::span<const std::byte>(buf.span()));
        }
        return;
    }
    const uint64_t row = si.sliceBytes() / uint64_t(si.dims.y);
    for (const Box3i& p : pieces({{0, 0, 0}, si.dims}, row, WindowedReader::kPieceBytes)) {
        const size_t n = size_t(row * uint64_t(p.size().y));
        buf.resize(std::max(buf.size(), n));
        source.readRegion(p, buf.span().first(n));
        f(std::span<const std::byte>(buf.span().first(n)));
    }
}

}  // namespace

std::array<double, 2> WindowedReader::percentileWindow(SourceReader& source) {
    const SourceInfo& si = source.info();
    LazyBuffer slice;
    // Pass 1: range of the raw samples (finite ones only).
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    uint64_t total = 0;
    forEachPiece(source, slice, [&](std::span<const std::byte> samples) {
        forEachSample(si.type, samples, [&](double v) {
            if (!std::isfinite(v)) return;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
            ++total;
        });
    });
    if (total == 0) fail<FormatError>(source.source(), "no finite sample values to window");
    // Pass 2: histogram. Integer data of range <= 2^20 gets one bin per value (exact).
    // (Integer samples are at most 32-bit: hi - lo is exact there.)
    const bool exact = isInteger(si.type) && hi - lo < double(1 << 20);
    const size_t bins = exact ? size_t(hi - lo) + 1 : size_t(1) << 20;
    const bool constant = !(hi > lo);
    std::vector<uint64_t> hist(bins, 0);
    forEachPiece(source, slice, [&](std::span<const std::byte> samples) {
        forEachSample(si.type, samples, [&](double v) {
            if (!std::isfinite(v)) return;
            const size_t b = exact ? size_t(v - lo)
                                   : std::min(bins - 1, size_t(fraction(v, lo, hi) * double(bins)));
            ++hist[b];
        });
    });
    auto rankValue = [&](uint64_t rank, bool upperEdge) {
        uint64_t seen = 0;
        for (size_t b = 0; b < bins; ++b) {
            seen += hist[b];
            if (seen > rank) {
                if (exact) return lo + double(b);
                return lerp(lo, hi, double(b + (upperEdge ? 1 : 0)) / double(bins));
            }
        }
        return hi;
    };
    const uint64_t rLo = uint64_t(std::floor(0.001 * double(total - 1)));
    const uint64_t rHi = uint64_t(std::ceil(0.999 * double(total - 1)));
    double wLo = rankValue(rLo, false), wHi = rankValue(rHi, true);
    if (constant) wLo = wHi = lo;
    // In the file's values (slope may be negative).
    double a = si.slope * wLo + si.intercept, b = si.slope * wHi + si.intercept;
    if (a > b) std::swap(a, b);
    if (!std::isfinite(a) || !std::isfinite(b))
        fail<FormatError>(source.source(),
                          "the default window {},{} (scaled by the file's slope {} and intercept "
                          "{}) is not finite: give `window` LO,HI",
                          wLo, wHi, si.slope, si.intercept);
    return {a, b};
}

WindowedReader::WindowedReader(std::unique_ptr<SourceReader> source, const ReaderOptions& options)
    : mSource(std::move(source)) {
    const SourceInfo& si = mSource->info();
    mInfo.dims = si.dims;
    mInfo.spacing = si.spacing;
    mInfo.format = si.format;
    VOXWALL_CHECK(si.channelCount() >= 1 && si.channelCount() <= kMaxChannels);
    mInfo.channels = si.channels;
    mInfo.interpretation = si.interpretation;
    checkDims(mSource->source(), si.dims);
    const std::string sliceName =
        fmt::format("{}x{} {}", si.dims.x, si.dims.y, scalarTypeName(si.type));
    if (si.type == ScalarType::UInt8 || si.type == ScalarType::UInt16) {
        mPassThrough = true;
        mInfo.sampleType = si.type == ScalarType::UInt8 ? SampleType::UInt8 : SampleType::UInt16;
        mInfo.mapping.slope = si.slope;
        mInfo.mapping.intercept = si.intercept;
        checkSliceFits(mSource->source(), si.sliceBytes(), sliceName);
        return;
    }
    mPassThrough = false;
    mInfo.sampleType = options.type.value_or(SampleType::UInt16);
    // A windowed slice is held twice: as read (mSlice) and as stored.
    checkSliceFits(mSource->source(), si.sliceBytes() + mInfo.sliceBytes(), sliceName);
    std::array<double, 2> w;
    if (options.window) {
        w = *options.window;
        if (!(w[0] < w[1]) || !std::isfinite(w[0]) || !std::isfinite(w[1]))
            fail<ValueError>(mSource->source(), "`window` needs LO < HI, got {},{}", w[0], w[1]);
    } else {
        w = percentileWindow(*mSource);
        if (!(w[0] < w[1])) {  // a constant volume: any non-empty window (w + 1 == w near 1e308)
            w[1] = std::max(w[0] + 1, std::nextafter(w[0], HUGE_VAL));
            if (!std::isfinite(w[1])) w = {std::nextafter(w[0], -HUGE_VAL), w[0]};
        }
    }
    mLo = w[0];
    mHi = w[1];
    const double maxOut = sampleMax(mInfo.sampleType);
    mInfo.mapping.slope = mHi / maxOut - mLo / maxOut;  // mHi - mLo may overflow to inf
    mInfo.mapping.intercept = mLo;
    mInfo.mapping.originalType = std::string(scalarTypeName(si.type));
    mInfo.mapping.window = w;
    // mSlice is sized by the first read: a slice, or a piece of a region.
    // 8/16-bit sources: one table lookup per sample instead of the arithmetic.
    if (scalarBytes(si.type) <= 2) {
        const size_t n = size_t(1) << (8 * scalarBytes(si.type));
        mLut.resize(n);
        for (size_t i = 0; i < n; ++i) {
            double raw;
            if (si.type == ScalarType::Int8)
                raw = double(int8_t(uint8_t(i)));
            else
                raw = double(int16_t(uint16_t(i)));
            const double v = si.slope * raw + si.intercept;
            mLut[i] = uint16_t(std::lround(fraction(v, mLo, mHi) * maxOut));
        }
    }
}

void WindowedReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    if (mPassThrough) {
        mSource->readSlices(z0, count, dst);
        return;
    }
    const SourceInfo& si = mSource->info();
    const size_t n = si.sliceSamples() * size_t(si.channelCount());
    mSlice.resize(si.sliceBytes());
    for (int64_t i = 0; i < count; ++i) {
        mSource->readSlices(z0 + i, 1, mSlice.span());
        mapSamples(mSlice.data(), n, dst.data() + size_t(i) * mInfo.sliceBytes());
    }
}

void WindowedReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * mInfo.voxelBytes());
    if (mPassThrough) {
        mSource->readRegion(box, dst);
        return;
    }
    const SourceInfo& si = mSource->info();
    const uint64_t channels = uint64_t(si.channelCount());
    const uint64_t row = uint64_t(box.size().x) * channels * scalarBytes(si.type);
    size_t done = 0;
    for (const Box3i& p : pieces(box, row, kPieceBytes)) {
        const size_t samples = size_t(p.volume()) * size_t(channels);
        const size_t n = size_t(row * uint64_t(p.size().y));
        mSlice.resize(std::max(mSlice.size(), n));
        mSource->readRegion(p, mSlice.span().first(n));
        mapSamples(mSlice.data(), samples, dst.data() + done);
        done += samples * sampleBytes(mInfo.sampleType);
    }
}

void WindowedReader::mapSamples(const std::byte* src, size_t n, std::byte* out) const {
    const SourceInfo& si = mSource->info();
    const double maxOut = sampleMax(mInfo.sampleType);
    const double lo = mLo, hi = mHi, slope = si.slope, inter = si.intercept;
    const bool out8 = mInfo.sampleType == SampleType::UInt8;
    auto put = [&](size_t k, uint16_t s) {
        if (out8)
            out[k] = std::byte(s);
        else
            std::memcpy(out + 2 * k, &s, 2);
    };
    if (!mLut.empty()) {
        if (scalarBytes(si.type) == 1)
            for (size_t k = 0; k < n; ++k) put(k, mLut[uint8_t(src[k])]);
        else
            for (size_t k = 0; k < n; ++k) put(k, mLut[load<uint16_t>(src + 2 * k)]);
        return;
    }
    size_t k = 0;
    forEachSample(si.type, std::span(src, n * scalarBytes(si.type)), [&](double raw) {
        const double v = slope * raw + inter;
        put(k++, uint16_t(std::lround(fraction(v, lo, hi) * maxOut)));  // NaN -> 0
    });
}

std::optional<uint32_t> WindowedReader::knownValue(const Box3i& box) const {
    if (!mPassThrough) return std::nullopt;
    const auto v = mSource->knownValue(box);
    if (!v || !(*v >= 0) || *v > 65535.0 || *v != std::floor(*v)) return std::nullopt;
    return uint32_t(*v);
}

std::unique_ptr<VolumeReader> toVolumeReader(std::unique_ptr<SourceReader> source,
                                             const ReaderOptions& options) {
    return std::make_unique<WindowedReader>(std::move(source), options);
}

}  // namespace voxwall::io
