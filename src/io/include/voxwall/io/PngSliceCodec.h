// voxwall/io/PngSliceCodec.h — one PNG per slice (libpng): 8/16-bit grayscale (1/2/4-bit gray
// is expanded to 8); gray+alpha, RGB and RGBA give every channel (or those options.channels
// names); palette images are expanded to RGB (RGBA with a tRNS chunk). 8-bit RGB(A) is
// `rgb`/`rgba`, 16-bit colour and gray+alpha `multichannel`. Spacing
// from the pHYs chunk when its unit is the metre (converted to mm). libpng's errors come back
// through setjmp/longjmp confined to C-only frames, then thrown as FormatError naming the file.
#pragma once

#include "voxwall/io/SliceStackReader.h"

namespace voxwall::io {

class PngSliceCodec final : public ImageSliceCodec {
  public:
    using ImageSliceCodec::ImageSliceCodec;
    std::string name() const override { return "png"; }
    SliceLayout probe(const std::filesystem::path& file) override;
    void decode(const std::filesystem::path& file, const SliceLayout& layout,
                std::span<std::byte> dst) override;
    /// A region decodes the rows up to its last (rows above it are decoded and dropped: a
    /// region further down a slice costs more), one row held; interlaced PNGs are read whole.
    void decodeRegion(const std::filesystem::path& file, const SliceLayout& layout,
                      const Box3i& rect, std::span<std::byte> dst) override;

    static bool looksLike(const std::filesystem::path& path);
};

}  // namespace voxwall::io
