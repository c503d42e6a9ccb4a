// voxwall/io/RawSliceCodec.h — one headerless raw file per slice: --dims X,Y (Z, if given, must
// be the number of files), --type, --big-endian, and --header-bytes skipped in each file.
#pragma once

#include "voxwall/io/SliceStackReader.h"

namespace voxwall::io {

class RawSliceCodec final : public SliceCodec {
  public:
    RawSliceCodec(int64_t width, int64_t height, ScalarType type, bool bigEndian,
                  uint64_t headerBytes);
    std::string name() const override { return "raw-slices"; }
    SliceLayout probe(const std::filesystem::path& file) override;
    void decode(const std::filesystem::path& file, const SliceLayout& layout,
                std::span<std::byte> dst) override;
    bool decodesRegions() const override { return true; }
    void decodeRegion(const std::filesystem::path& file, const SliceLayout& layout,
                      const Box3i& rect, std::span<std::byte> dst) override;

  private:
    SliceLayout mLayout;
    bool mSwap;
    uint64_t mHeader;
};

}  // namespace voxwall::io
