// voxwall/io/TiffReader.h — TIFF through libtiff: one multi-page file (a page per z), or a
// folder of single-page files (TiffSliceCodec with SliceStackReader).
//
// Grayscale 8/16-bit (also signed, 32-bit and float samples, which are windowed), strips or
// tiles, classic or BigTIFF, any compression libtiff was built with (LZW, Deflate, PackBits,
// ...). More than one sample per pixel (RGB) needs one channel in options.channels.
// Reduced-resolution pages (thumbnails) are skipped. Spacing from ImageJ's description (spacing=)
// and X/YResolution with a centimetre or inch unit. libtiff's messages are captured into the thrown
// errors.
#pragma once

#include <memory>
#include <vector>

#include "voxwall/io/SliceStackReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class TiffReader final : public SourceReader {
  public:
    TiffReader(const std::filesystem::path& path, const ReaderOptions& options);
    ~TiffReader() override;
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mPath; }

    static bool looksLike(const std::filesystem::path& path);

  private:
    void scanPages();

    std::filesystem::path mPath;
    void* mTiff = nullptr;         // TIFF*, kept out of the header
    std::vector<uint32_t> mPages;  // directory index of each z (full-resolution pages)
    int64_t mCurrent = -1;         // directory index libtiff is on
    int mChannel = 0;
    SourceInfo mInfo;
};

class TiffSliceCodec final : public SliceCodec {
  public:
    explicit TiffSliceCodec(int channel) : mChannel(channel) {}
    std::string name() const override { return "tiff"; }
    SliceLayout probe(const std::filesystem::path& file) override;
    void decode(const std::filesystem::path& file, const SliceLayout& layout,
                std::span<std::byte> dst) override;

  private:
    int mChannel;  // -1: none given
};

}  // namespace voxwall::io
