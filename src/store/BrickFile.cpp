#include "voxwall/store/BrickFile.h"

#include <cstring>
#include <limits>
#include <type_traits>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/wavelet/CoefficientCodec.h"
#include "voxwall/wavelet/ColourTransform.h"
#include "voxwall/wavelet/HaarPyramid.h"

namespace voxwall::store {

namespace {

constexpr char kMagic[4] = {'V', 'X', 'W', 'B'};
constexpr uint8_t kVersion = 1;    // single-channel bricks (channels byte 0)
constexpr uint8_t kVersionMc = 2;  // C > 1: channels byte = C | (rct ? 0x80 : 0)
constexpr uint8_t kRctBit = 0x80;

template <class T>
void putLE(std::vector<std::byte>& out, size_t at, T v) {
    for (size_t i = 0; i < sizeof(T); ++i) out[at + i] = std::byte(uint8_t(uint64_t(v) >> (8 * i)));
}
template <class T>
T getLE(std::span<const std::byte> in, size_t at) {
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(uint8_t(in[at + i])) << (8 * i);
    return T(v);
}

template <class C>
void clampToSamples(std::vector<C>& v, SampleType type) {
    const C hi = C(std::min<uint32_t>(sampleMax(type), uint32_t(std::numeric_limits<C>::max())));
    for (auto& x : v) x = std::clamp<C>(x, 0, hi);
}

// The low-pass of the chroma channels of an RCT brick is signed: coded like details.
bool signedLowPass(bool rct, int channel) {
    return rct && (channel == 1 || channel == 2);
}

}  // namespace

uint64_t BrickHeader::prefixBytes(int level) const {
    // Chunk sizes come from the file: a sum that wraps saturates, so it never fits any prefix.
    uint64_t n = headerBytes(levels, channels);
    const size_t chunks = size_t(levels - level + 1) * size_t(channels);
    for (size_t j = 0; j < chunks; ++j) {
        const auto sum = addChecked(n, chunkBytes[j]);
        if (!sum) return UINT64_MAX;
        n = *sum;
    }
    return n;
}

template <class C>
EncodedBrick encodeBrick(std::vector<C>& values, Vec3i dims, int levels, SampleType type,
                         uint32_t threshold, int zstdLevel, int channels, bool rct) {
    const size_t sb = sampleBytes(type);
    const size_t n = size_t(dims.product());
    VOXWALL_CHECK(channels >= 1 && channels <= kMaxChannels && values.size() == n * channels);
    VOXWALL_CHECK(!rct || (channels >= 3 && sb == 1 && threshold == 0));
    VOXWALL_CHECK(channels == 1 || threshold == 0);
    std::vector<C> original;
    if (threshold > 0) original = values;
    // bands[c][j]: band j of channel c; per-thread storage reused across bricks (a fresh band
    // per brick is a fresh mmap-ed, page-faulted allocation).
    thread_local std::vector<std::vector<std::vector<C>>> bands;
    if (bands.size() < size_t(channels)) bands.resize(size_t(channels));
    for (int c = 0; c < channels; ++c)
        wavelet::HaarPyramid<C>::forwardInto(values.data() + size_t(c) * n, dims, levels,
                                             bands[size_t(c)]);
    if (threshold > 0) {
        const int32_t t = int32_t(std::min<uint32_t>(threshold, 1u << 30));
        for (size_t j = 1; j < bands[0].size(); ++j)
            for (auto& c : bands[0][j])
                if (c >= -t && c <= t) c = 0;
    }
    EncodedBrick enc;
    enc.header.dims = dims;
    enc.header.levels = levels;
    enc.header.sampleBytes = int(sb);
    enc.header.channels = channels;
    enc.header.rct = rct;
    const size_t hdr = BrickHeader::headerBytes(levels, channels);
    enc.bytes.reserve(hdr + n * sb * size_t(channels));  // more than most bricks code to
    enc.bytes.resize(hdr);
    for (size_t j = 0; j <= size_t(levels); ++j)
        for (int c = 0; c < channels; ++c) {
            const bool low = j == 0;
            const bool sgn = !low || signedLowPass(rct, c);
            const auto kind = sgn ? wavelet::BandKind::Detail : wavelet::BandKind::LowPass;
            const int planes = sgn ? wavelet::detailPlanes(sb) : wavelet::lowPlanes(sb);
            enc.header.chunkBytes.push_back(
                wavelet::encodeBand<C>(bands[size_t(c)][j], kind, planes, zstdLevel, enc.bytes));
        }
    std::memcpy(enc.bytes.data(), kMagic, 4);
    putLE<uint8_t>(enc.bytes, 4, channels == 1 ? kVersion : kVersionMc);
    putLE<uint8_t>(enc.bytes, 5, uint8_t(levels));
    putLE<uint8_t>(enc.bytes, 6, uint8_t(sb));
    putLE<uint8_t>(enc.bytes, 7, channels == 1 ? 0 : uint8_t(channels | (rct ? kRctBit : 0)));
    putLE<uint32_t>(enc.bytes, 8, uint32_t(dims.x));
    putLE<uint32_t>(enc.bytes, 12, uint32_t(dims.y));
    putLE<uint32_t>(enc.bytes, 16, uint32_t(dims.z));
    putLE<uint32_t>(enc.bytes, 20, uint32_t(enc.header.chunkBytes.size()));
    for (size_t j = 0; j < enc.header.chunkBytes.size(); ++j)
        putLE<uint64_t>(enc.bytes, 24 + 8 * j, enc.header.chunkBytes[j]);

    if (threshold > 0) {
        // The error the user accepted: decode level 0 from what was written and compare.
        const auto decoded = decodeBrick<C>(enc.bytes, enc.header, 0, type, "<encoded brick>");
        for (size_t i = 0; i < decoded.size(); ++i)
            enc.maxError = std::max(enc.maxError,
                                    uint32_t(std::abs(int32_t(decoded[i]) - int32_t(original[i]))));
    }
    return enc;
}

BrickHeader parseBrickHeader(std::span<const std::byte> prefix, const std::filesystem::path& file) {
    if (prefix.size() < 24 || std::memcmp(prefix.data(), kMagic, 4) != 0)
        fail<FormatError>(file, "not a voxwall brick file (bad magic)");
    const uint8_t version = getLE<uint8_t>(prefix, 4);
    if (version != kVersion && version != kVersionMc)
        fail<FormatError>(file, "unsupported brick version {}", version);
    BrickHeader h;
    h.levels = getLE<uint8_t>(prefix, 5);
    h.sampleBytes = getLE<uint8_t>(prefix, 6);
    const uint8_t ch = getLE<uint8_t>(prefix, 7);
    if (version == kVersion) {
        if (ch != 0) fail<FormatError>(file, "corrupt brick header (channels byte {})", ch);
    } else {
        h.channels = ch & 0x1f;
        h.rct = (ch & kRctBit) != 0;
        if (h.channels < 2 || h.channels > kMaxChannels || (ch & 0x60) ||
            (h.rct && (h.channels < 3 || h.sampleBytes != 1)))
            fail<FormatError>(file, "corrupt brick header (channels byte {})", ch);
    }
    h.dims = {getLE<uint32_t>(prefix, 8), getLE<uint32_t>(prefix, 12), getLE<uint32_t>(prefix, 16)};
    const uint32_t chunks = getLE<uint32_t>(prefix, 20);
    const int64_t m = int64_t{1} << std::min(h.levels, 30);
    if (h.levels > 12 || (h.sampleBytes != 1 && h.sampleBytes != 2) ||
        chunks != uint32_t(h.levels + 1) * uint32_t(h.channels) || h.dims.x <= 0 || h.dims.y <= 0 ||
        h.dims.z <= 0 || h.dims.x % m || h.dims.y % m || h.dims.z % m)
        fail<FormatError>(file, "corrupt brick header");
    checkDims(file, h.dims, "brick dims");
    if (prefix.size() < BrickHeader::headerBytes(h.levels, h.channels))
        fail<FormatError>(file,
                          "truncated brick header: {} levels of {} channels need {} bytes, {} "
                          "were read",
                          h.levels, h.channels, BrickHeader::headerBytes(h.levels, h.channels),
                          prefix.size());
    for (uint32_t j = 0; j < chunks; ++j)
        h.chunkBytes.push_back(getLE<uint64_t>(prefix, 24 + 8 * j));
    return h;
}

namespace {

// Decodes band 0 and refines it to one level above `level`, then hands the last step to `finish`:
// finish(low, lowDims, details), details empty when level is the coarsest stored one (then `low`
// is the answer). Band and step buffers are per-thread scratch that only grows, so a brick costs
// no allocation or zero-fill once the thread has decoded one like it.
template <class C, class Finish>
void decodeLevels(std::span<const std::byte> prefix, const BrickHeader& h, int level,
                  const std::filesystem::path& file, int channel, Finish&& finish) {
    VOXWALL_CHECK(level >= 0 && level <= h.levels);
    VOXWALL_CHECK(channel >= 0 && channel < h.channels);
    if (prefix.size() < h.prefixBytes(level))
        fail<FormatError>(file, "truncated: level {} needs {} bytes, have {}", level,
                          h.prefixBytes(level), prefix.size());
    const size_t sb = size_t(h.sampleBytes);
    const size_t nch = size_t(h.channels);
    const bool signedLow = signedLowPass(h.rct, channel);
    Vec3i d = ceilDiv(h.dims, int64_t{1} << h.levels);
    thread_local std::vector<C> curBuf, nextBuf, detailBuf;
    auto grow = [](std::vector<C>& v, size_t n) {
        if (v.size() < n) v.resize(n);
    };
    const int steps = h.levels - level;
    // Each chunk is bounded by the bytes actually there before it is looked at: chunk sizes come
    // from the file, and a sum that wraps would otherwise pass the check above.
    // Band j of this channel is chunk j * C + channel; the chunks before it are skipped (their
    // sizes are bounded by the prefix check above, which saturates instead of wrapping).
    size_t at = BrickHeader::headerBytes(h.levels, h.channels);
    size_t next = 0;  // index of the chunk that starts at `at`
    auto chunk = [&](int j) {
        const size_t want = size_t(j) * nch + size_t(channel);
        for (; next < want; ++next) at += size_t(h.chunkBytes[next]);
        const uint64_t bytes = h.chunkBytes[want];
        if (at > prefix.size() || bytes > prefix.size() - at)
            throw FormatError(
                fmt::format("chunk {} of {} bytes at offset {} runs past the {} "
                            "bytes read",
                            want, bytes, at, prefix.size()));
        const auto span = prefix.subspan(at, size_t(bytes));
        at += size_t(bytes);
        ++next;
        return span;
    };
    try {
        const auto low0 = chunk(0);
        size_t n = size_t(d.product());
        grow(curBuf, n);
        wavelet::decodeBand<C>(low0,
                               signedLow ? wavelet::BandKind::Detail : wavelet::BandKind::LowPass,
                               signedLow ? wavelet::detailPlanes(sb) : wavelet::lowPlanes(sb),
                               std::span<C>(curBuf.data(), n));
        for (int j = 1; j <= steps; ++j) {
            const auto band = chunk(j);
            grow(detailBuf, 7 * n);
            const std::span<C> details(detailBuf.data(), 7 * n);
            wavelet::decodeBand<C>(band, wavelet::BandKind::Detail, wavelet::detailPlanes(sb),
                                   details);
            const std::span<const C> low(curBuf.data(), n);
            if (j == steps) {
                finish(low, d, std::span<const C>(details));
                return;
            }
            grow(nextBuf, 8 * n);
            wavelet::HaarPyramid<C>::inverseStepTo(low, d, details, nextBuf.data());
            curBuf.swap(nextBuf);
            d = d * 2;
            n *= 8;
        }
    } catch (const FormatError& e) {
        fail<FormatError>(file, "corrupt brick: {}", e.what());
    }
    finish(std::span<const C>(curBuf.data(), size_t(d.product())), d, std::span<const C>());
}

// Every channel decoded to its own level-k brick (per-thread scratch), then interleaved into the
// output with the colour transform undone and the samples clamped.
template <class T, class C>
void decodeInterleaved(std::span<const std::byte> prefix, const BrickHeader& h, int level,
                       const std::filesystem::path& file, T* out, int64_t rowStride,
                       int64_t planeStride, C maxValue) {
    const int nch = h.channels;
    const Vec3i d = ceilDiv(h.dims, int64_t{1} << level);
    const size_t n = size_t(d.product());
    thread_local std::vector<C> planar;
    if (planar.size() < n * size_t(nch)) planar.resize(n * size_t(nch));
    for (int c = 0; c < nch; ++c) {
        C* dst = planar.data() + size_t(c) * n;
        decodeLevels<C>(prefix, h, level, file, c,
                        [&](std::span<const C> low, Vec3i ld, std::span<const C> details) {
                            if (details.empty())
                                std::copy(low.begin(), low.end(), dst);
                            else
                                wavelet::HaarPyramid<C>::inverseStepTo(low, ld, details, dst);
                        });
    }
    const C* p = planar.data();
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y) {
            const size_t row = size_t((z * d.y + y) * d.x);
            T* o = out + (z * planeStride + y * rowStride) * nch;
            for (int64_t x = 0; x < d.x; ++x) {
                const size_t i = row + size_t(x);
                T* v = o + x * nch;
                int c0 = 0;
                if (h.rct) {
                    C r, g, b;
                    wavelet::rctInverse(p[i], p[n + i], p[2 * n + i], r, g, b);
                    v[0] = T(std::clamp<C>(r, C(0), maxValue));
                    v[1] = T(std::clamp<C>(g, C(0), maxValue));
                    v[2] = T(std::clamp<C>(b, C(0), maxValue));
                    c0 = 3;
                }
                for (int c = c0; c < nch; ++c)
                    v[c] = T(std::clamp<C>(p[size_t(c) * n + i], C(0), maxValue));
            }
        }
}

}  // namespace

template <class C>
std::vector<C> decodeBrick(std::span<const std::byte> prefix, const BrickHeader& h, int level,
                           SampleType type, const std::filesystem::path& file, bool clamp,
                           int channel) {
    std::vector<C> out;
    if (channel < 0 || channel >= h.channels)
        throw ValueError(fmt::format("{}: channel {} is not in the brick (channels 0..{})",
                                     file.string(), channel, h.channels - 1));
    if (h.rct && channel < 3) clamp = false;  // Y, Cb, Cr: not samples
    decodeLevels<C>(prefix, h, level, file, channel,
                    [&](std::span<const C> low, Vec3i d, std::span<const C> details) {
                        if (details.empty())
                            out.assign(low.begin(), low.end());
                        else
                            wavelet::HaarPyramid<C>::inverseStep(low, d, details, out);
                    });
    if (clamp) clampToSamples(out, type);
    return out;
}

template <class T>
void decodeBrickSamples(std::span<const std::byte> prefix, const BrickHeader& h, int level,
                        SampleType type, const std::filesystem::path& file, T* out,
                        int64_t rowStride, int64_t planeStride) {
    using C = std::conditional_t<std::is_same_v<T, uint8_t>, int16_t, int32_t>;
    const C maxValue =
        C(std::min<uint32_t>(sampleMax(type), uint32_t(std::numeric_limits<T>::max())));
    if (h.channels > 1) {
        decodeInterleaved<T, C>(prefix, h, level, file, out, rowStride, planeStride, maxValue);
        return;
    }
    decodeLevels<C>(prefix, h, level, file, 0,
                    [&](std::span<const C> low, Vec3i d, std::span<const C> details) {
                        if (!details.empty()) {
                            wavelet::HaarPyramid<C>::inverseStepToSamples(
                                low, d, details, out, rowStride, planeStride, maxValue);
                            return;
                        }
                        for (int64_t z = 0; z < d.z; ++z)
                            for (int64_t y = 0; y < d.y; ++y) {
                                const C* s = low.data() + (z * d.y + y) * d.x;
                                T* row = out + z * planeStride + y * rowStride;
                                for (int64_t x = 0; x < d.x; ++x)
                                    row[x] = T(std::clamp<C>(s[x], C(0), maxValue));
                            }
                    });
}

template EncodedBrick encodeBrick<int16_t>(std::vector<int16_t>&, Vec3i, int, SampleType, uint32_t,
                                           int, int, bool);
template EncodedBrick encodeBrick<int32_t>(std::vector<int32_t>&, Vec3i, int, SampleType, uint32_t,
                                           int, int, bool);
template std::vector<int16_t> decodeBrick<int16_t>(std::span<const std::byte>, const BrickHeader&,
                                                   int, SampleType, const std::filesystem::path&,
                                                   bool, int);
template void decodeBrickSamples<uint8_t>(std::span<const std::byte>, const BrickHeader&, int,
                                          SampleType, const std::filesystem::path&, uint8_t*,
                                          int64_t, int64_t);
template void decodeBrickSamples<uint16_t>(std::span<const std::byte>, const BrickHeader&, int,
                                           SampleType, const std::filesystem::path&, uint16_t*,
                                           int64_t, int64_t);
template std::vector<int32_t> decodeBrick<int32_t>(std::span<const std::byte>, const BrickHeader&,
                                                   int, SampleType, const std::filesystem::path&,
                                                   bool, int);

}  // namespace voxwall::store
