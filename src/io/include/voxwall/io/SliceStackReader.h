// voxwall/io/SliceStackReader.h — the slice files of a folder, in order, and a reader that stacks
// them: one file per z, opened only when z reaches it.
//
// Order is the natural sort of file names ("slice2" before "slice10"). When every name has a
// number at the same place between the same prefix and suffix, the numbers must be consecutive:
// a gap is a missing slice, an error naming it.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "voxwall/io/SourceReader.h"

namespace voxwall::io {

/// Natural order: digit runs compare as numbers, the rest as text.
bool naturalLess(const std::string& a, const std::string& b);

/// Non-hidden regular files of `folder` that `accept` takes, naturally sorted; FormatError when
/// there are none ("no `what` files") or, with `numberedSequence`, the numbered sequence has a
/// gap. Formats whose files say where they lie (DICOM: Image Position) pass false: their names
/// (1, 5, 9 ... from a PACS export) order nothing.
std::vector<std::filesystem::path> listSlices(
    const std::filesystem::path& folder,
    const std::function<bool(const std::filesystem::path&)>& accept, const std::string& what,
    bool numberedSequence = true);

/// What one slice file holds.
struct SliceLayout {
    int64_t width = 0, height = 0;
    ScalarType type = ScalarType::UInt8;
    std::optional<std::array<double, 3>> spacing;  ///< if the file records it
    /// The channels decoded (voxel-interleaved), as the codec's options chose them.
    std::vector<ChannelInfo> channels{ChannelInfo{"grey"}};
    Interpretation interpretation = Interpretation::Grey;
    bool operator==(const SliceLayout& o) const {
        return width == o.width && height == o.height && type == o.type &&
               channels.size() == o.channels.size() && interpretation == o.interpretation;
    }
};

/// Reads one slice file of a format.
class SliceCodec {
  public:
    virtual ~SliceCodec() = default;
    virtual std::string name() const = 0;  ///< the format, e.g. "tiff"
    /// Reads the file's header only.
    virtual SliceLayout probe(const std::filesystem::path& file) = 0;
    /// Decodes the file's samples into dst (width*height voxels of the probed channels and type).
    virtual void decode(const std::filesystem::path& file, const SliceLayout& layout,
                        std::span<std::byte> dst) = 0;
    /// Whether decodeRegion decodes only what it is asked for (at most a row or a strip more).
    virtual bool decodesRegions() const { return false; }
    /// Decodes the voxels of rect's x and y ranges (its z is ignored) into dst, row by row.
    virtual void decodeRegion(const std::filesystem::path& file, const SliceLayout& layout,
                              const Box3i& rect, std::span<std::byte> dst);
};

/// A codec of image files that record their own layout (TIFF, PNG): the channels are those the
/// options name (all, by default), and regions are decoded in parts while every slice probed so
/// far allows it.
class ImageSliceCodec : public SliceCodec {
  public:
    explicit ImageSliceCodec(ReaderOptions options) : mOptions(std::move(options)) {}
    bool decodesRegions() const override { return mRegions; }

  protected:
    ReaderOptions mOptions;  // channels
    bool mRegions = true;    // every slice probed so far can be read in parts
    bool mProbed = false;    // a slice was probed (what the stack's files share is said once)
};

/// A stack of slice files, one per z. Every file's header is checked at construction (size and
/// type must agree: an error now is better than a half-converted volume).
class SliceStackReader final : public SourceReader {
  public:
    SliceStackReader(std::filesystem::path folder, std::vector<std::filesystem::path> files,
                     std::unique_ptr<SliceCodec> codec, bool checkAll = true);
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mFolder; }
    bool readsRegions() const override { return mCodec->decodesRegions(); }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

  private:
    std::filesystem::path mFolder;
    std::vector<std::filesystem::path> mFiles;
    std::unique_ptr<SliceCodec> mCodec;
    SliceLayout mLayout;
    SourceInfo mInfo;
};

}  // namespace voxwall::io
