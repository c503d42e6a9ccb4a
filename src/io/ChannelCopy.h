// ChannelCopy.h — copying chosen channels between voxel-interleaved buffers (io-internal).
#pragma once

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <span>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

/// For each of n voxels, copies channels keep[0..] of src (srcChannels interleaved samples of
/// `bytes` bytes per voxel) to channels dstFirst.. of dst (dstChannels per voxel).
inline void copyChannels(const std::byte* src, size_t srcChannels, std::span<const int> keep,
                         size_t n, size_t bytes, std::byte* dst, size_t dstChannels,
                         size_t dstFirst = 0) {
    if (srcChannels == keep.size() && dstChannels == keep.size() && dstFirst == 0) {
        bool identity = true;
        for (size_t j = 0; j < keep.size(); ++j) identity = identity && keep[j] == int(j);
        if (identity) {
            std::memcpy(dst, src, n * srcChannels * bytes);
            return;
        }
    }
    if (bytes == 1) {  // the common case (8-bit colour), without a memcpy per sample
        const auto* s = reinterpret_cast<const unsigned char*>(src);
        auto* d = reinterpret_cast<unsigned char*>(dst) + dstFirst;
        for (size_t i = 0; i < n; ++i)
            for (size_t j = 0; j < keep.size(); ++j)
                d[i * dstChannels + j] = s[i * srcChannels + size_t(keep[j])];
        return;
    }
    for (size_t i = 0; i < n; ++i)
        for (size_t j = 0; j < keep.size(); ++j)
            std::memcpy(dst + ((i * dstChannels) + dstFirst + j) * bytes,
                        src + (i * srcChannels + size_t(keep[j])) * bytes, bytes);
}

/// The channels of a file whose voxels hold n samples: n = 1 grey; colour (photometric RGB, NRRD
/// kind RGB-color, ...) with 3 or 4 samples R,G,B[,A], `rgb`/`rgba` when 8-bit, `multichannel`
/// otherwise; anything else ch0.. (`multichannel`). More than 65536 is refused.
struct FileChannels {
    std::vector<ChannelInfo> all;
    Interpretation whole = Interpretation::Grey;
};
inline FileChannels fileChannels(const std::filesystem::path& file, int64_t n, bool colour,
                                 bool eightBit) {
    if (n < 1 || n > 65536)
        fail<FormatError>(file, "{} channels per voxel: voxwall reads 1..65536", n);
    FileChannels f;
    if (n == 1) {
        f.all = defaultChannels(1, Interpretation::Grey);
        return f;
    }
    if (colour && (n == 3 || n == 4)) {
        const auto i = n == 3 ? Interpretation::Rgb : Interpretation::Rgba;
        f.all = defaultChannels(int(n), i);
        f.whole = eightBit ? i : Interpretation::Multichannel;
        return f;
    }
    const auto palette = defaultChannels(kMaxChannels, Interpretation::Multichannel);
    for (int64_t k = 0; k < n; ++k)
        f.all.push_back({fmt::format("ch{}", k), palette[size_t(k) % palette.size()].colour});
    f.whole = Interpretation::Multichannel;
    return f;
}

/// chooseChannels applied to fileChannels, written into `info`; returns the chosen indices.
template <class Info>
std::vector<int> applyChannels(const std::filesystem::path& file, const ReaderOptions& options,
                               const FileChannels& f, Info& info) {
    ChannelChoice c = chooseChannels(file, options, f.all, f.whole);
    info.channels = std::move(c.channels);
    info.interpretation = c.interpretation;
    return c.index;
}

}  // namespace voxwall::io
