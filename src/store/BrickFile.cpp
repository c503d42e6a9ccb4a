#include "voxwall/store/BrickFile.h"

#include <cstring>
#include <limits>
#include <type_traits>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/wavelet/CoefficientCodec.h"
#include "voxwall/wavelet/HaarPyramid.h"

namespace voxwall::store {

namespace {

constexpr char kMagic[4] = {'V', 'X', 'W', 'B'};
constexpr uint8_t kVersion = 1;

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

}  // namespace

uint64_t BrickHeader::prefixBytes(int level) const {
    // Chunk sizes come from the file: a sum that wraps saturates, so it never fits any prefix.
    uint64_t n = headerBytes(levels);
    for (int j = 0; j <= levels - level; ++j) {
        const auto sum = addChecked(n, chunkBytes[size_t(j)]);
        if (!sum) return UINT64_MAX;
        n = *sum;
    }
    return n;
}

template <class C>
EncodedBrick encodeBrick(std::vector<C>& values, Vec3i dims, int levels, SampleType type,
                         uint32_t threshold, int zstdLevel) {
    const size_t sb = sampleBytes(type);
    std::vector<C> original;
    if (threshold > 0) original = values;
    auto bands = wavelet::HaarPyramid<C>::forward(values, dims, levels);
    if (threshold > 0) {
        const int32_t t = int32_t(std::min<uint32_t>(threshold, 1u << 30));
        for (size_t j = 1; j < bands.size(); ++j)
            for (auto& c : bands[j])
                if (c >= -t && c <= t) c = 0;
    }
    EncodedBrick enc;
    enc.header.dims = dims;
    enc.header.levels = levels;
    enc.header.sampleBytes = int(sb);
    const size_t hdr = BrickHeader::headerBytes(levels);
    enc.bytes.resize(hdr);
    for (size_t j = 0; j < bands.size(); ++j) {
        const auto kind = j == 0 ? wavelet::BandKind::LowPass : wavelet::BandKind::Detail;
        const int planes = j == 0 ? wavelet::lowPlanes(sb) : wavelet::detailPlanes(sb);
        enc.header.chunkBytes.push_back(
            wavelet::encodeBand<C>(bands[j], kind, planes, zstdLevel, enc.bytes));
    }
    std::memcpy(enc.bytes.data(), kMagic, 4);
    putLE<uint8_t>(enc.bytes, 4, kVersion);
    putLE<uint8_t>(enc.bytes, 5, uint8_t(levels));
    putLE<uint8_t>(enc.bytes, 6, uint8_t(sb));
    putLE<uint8_t>(enc.bytes, 7, 0);
    putLE<uint32_t>(enc.bytes, 8, uint32_t(dims.x));
    putLE<uint32_t>(enc.bytes, 12, uint32_t(dims.y));
    putLE<uint32_t>(enc.bytes, 16, uint32_t(dims.z));
    putLE<uint32_t>(enc.bytes, 20, uint32_t(levels + 1));
    for (size_t j = 0; j < bands.size(); ++j)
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
    if (getLE<uint8_t>(prefix, 4) != kVersion)
        fail<FormatError>(file, "unsupported brick version {}", getLE<uint8_t>(prefix, 4));
    BrickHeader h;
    h.levels = getLE<uint8_t>(prefix, 5);
    h.sampleBytes = getLE<uint8_t>(prefix, 6);
    h.dims = {getLE<uint32_t>(prefix, 8), getLE<uint32_t>(prefix, 12), getLE<uint32_t>(prefix, 16)};
    const uint32_t chunks = getLE<uint32_t>(prefix, 20);
    const int64_t m = int64_t{1} << std::min(h.levels, 30);
    if (h.levels > 12 || (h.sampleBytes != 1 && h.sampleBytes != 2) ||
        chunks != uint32_t(h.levels + 1) || h.dims.x <= 0 || h.dims.y <= 0 || h.dims.z <= 0 ||
        h.dims.x % m || h.dims.y % m || h.dims.z % m)
        fail<FormatError>(file, "corrupt brick header");
    checkDims(file, h.dims, "brick dims");
    if (prefix.size() < BrickHeader::headerBytes(h.levels))
        fail<FormatError>(file, "truncated brick header");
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
                  const std::filesystem::path& file, Finish&& finish) {
    VOXWALL_CHECK(level >= 0 && level <= h.levels);
    if (prefix.size() < h.prefixBytes(level))
        fail<FormatError>(file, "truncated: level {} needs {} bytes, have {}", level,
                          h.prefixBytes(level), prefix.size());
    const size_t sb = size_t(h.sampleBytes);
    size_t at = BrickHeader::headerBytes(h.levels);
    Vec3i d = ceilDiv(h.dims, int64_t{1} << h.levels);
    thread_local std::vector<C> curBuf, nextBuf, detailBuf;
    auto grow = [](std::vector<C>& v, size_t n) {
        if (v.size() < n) v.resize(n);
    };
    const int steps = h.levels - level;
    // Each chunk is bounded by the bytes actually there before it is looked at: chunk sizes come
    // from the file, and a sum that wraps would otherwise pass the check above.
    auto chunk = [&](int j) {
        const uint64_t bytes = h.chunkBytes[size_t(j)];
        if (at > prefix.size() || bytes > prefix.size() - at)
            throw FormatError(
                fmt::format("chunk {} of {} bytes at offset {} runs past the {} "
                            "bytes read",
                            j, bytes, at, prefix.size()));
        const auto span = prefix.subspan(at, size_t(bytes));
        at += size_t(bytes);
        return span;
    };
    try {
        const auto low0 = chunk(0);
        size_t n = size_t(d.product());
        grow(curBuf, n);
        wavelet::decodeBand<C>(low0, wavelet::BandKind::LowPass, wavelet::lowPlanes(sb),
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

}  // namespace

template <class C>
std::vector<C> decodeBrick(std::span<const std::byte> prefix, const BrickHeader& h, int level,
                           SampleType type, const std::filesystem::path& file, bool clamp) {
    std::vector<C> out;
    decodeLevels<C>(prefix, h, level, file,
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
    decodeLevels<C>(prefix, h, level, file,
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
                                           int);
template EncodedBrick encodeBrick<int32_t>(std::vector<int32_t>&, Vec3i, int, SampleType, uint32_t,
                                           int);
template std::vector<int16_t> decodeBrick<int16_t>(std::span<const std::byte>, const BrickHeader&,
                                                   int, SampleType, const std::filesystem::path&,
                                                   bool);
template void decodeBrickSamples<uint8_t>(std::span<const std::byte>, const BrickHeader&, int,
                                          SampleType, const std::filesystem::path&, uint8_t*,
                                          int64_t, int64_t);
template void decodeBrickSamples<uint16_t>(std::span<const std::byte>, const BrickHeader&, int,
                                           SampleType, const std::filesystem::path&, uint16_t*,
                                           int64_t, int64_t);
template std::vector<int32_t> decodeBrick<int32_t>(std::span<const std::byte>, const BrickHeader&,
                                                   int, SampleType, const std::filesystem::path&,
                                                   bool);

}  // namespace voxwall::store
