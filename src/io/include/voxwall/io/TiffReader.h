// voxwall/io/TiffReader.h — TIFF through libtiff: one multi-page file (a page per z), or a
// folder of single-page files (TiffSliceCodec with SliceStackReader).
//
// Grayscale 8/16-bit (also signed, 32-bit and float samples, which are windowed), strips or
// tiles, classic or BigTIFF, any compression libtiff was built with (LZW, Deflate, PackBits,
// ...). Channels: every sample of a pixel (RGB/RGBA, chunky or planar), or those
// options.channels names; 8-bit RGB(A) is `rgb`/`rgba`, anything else `multichannel`. ImageJ
// hyperstacks (channels=/slices=/frames=, pages c fastest, then z, then t) and OME-TIFF (OME-XML
// SizeC/Z/T, DimensionOrder, TiffData, physical sizes, channel names and colours) are read in
// their real axis order, one time point (options.time) at a time; a description that does not
// match the pages is refused (TiffLayout.h). Reduced-resolution pages (thumbnails) are skipped.
// Spacing from ImageJ's description (spacing=), OME physical sizes (in mm) and X/YResolution
// with a centimetre or inch unit. libtiff's messages are captured into the thrown errors.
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
    /// Regions: uncompressed pages row by row, compressed ones by the strips or tiles that meet
    /// them, where a strip or tile decodes to at most 16 MiB.
    bool readsRegions() const override { return mRegions; }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

    static bool looksLike(const std::filesystem::path& path);

  private:
    void scanPages(const ReaderOptions& options);
    void readPages(const Box3i& box, std::span<std::byte> dst);

    std::filesystem::path mPath;
    void* mTiff = nullptr;          // TIFF*, kept out of the header
    std::vector<uint32_t> mPages;   // directory index of each z (full-resolution pages)
    int64_t mCurrent = -1;          // directory index libtiff is on
    int mSpp = 1;                   // samples per pixel of every page
    std::vector<int> mKeep;         // samples of a page read (channels stored in samples)
    size_t mPagesPerZ = 1;          // pages read per slice (channels stored as pages)
    std::vector<uint32_t> mPlanes;  // directory of each (z, page channel), z slowest
    bool mRegions = true;           // every page can be read in parts
    SourceInfo mInfo;
};

/// Slices are read in parts where they can be as TiffReader's pages.
class TiffSliceCodec final : public ImageSliceCodec {
  public:
    using ImageSliceCodec::ImageSliceCodec;
    std::string name() const override { return "tiff"; }
    SliceLayout probe(const std::filesystem::path& file) override;
    void decode(const std::filesystem::path& file, const SliceLayout& layout,
                std::span<std::byte> dst) override;
    void decodeRegion(const std::filesystem::path& file, const SliceLayout& layout,
                      const Box3i& rect, std::span<std::byte> dst) override;
};

}  // namespace voxwall::io
