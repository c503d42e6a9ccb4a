// voxwall/io/WindowedReader.h — turns a format's SourceReader into the VolumeReader the
// converter sees.
//
// uint8 and uint16 samples pass through as they are (a file's own slope/intercept is recorded in
// VolumeInfo::mapping). Every other type (int8, int16, int32, uint32, float32, float64) is mapped
// to uint16, or uint8 when options.type says so, through a window [LO, HI] of the file's values
// (after its slope/intercept): LO -> 0, HI -> max, linear and rounded in between, clamped
// outside, NaN -> 0. The window is options.window, or by default the 0.1 and 99.9 percentiles,
// found by two streaming passes (min/max, then a histogram of at most 2^20 bins, exact for
// integer data of smaller range) holding one slice at a time, or, from a source that reads
// regions, pieces of at most kPieceBytes.
#pragma once

#include <memory>
#include <vector>

#include "voxwall/io/ReadLimits.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class WindowedReader final : public VolumeReader {
  public:
    WindowedReader(std::unique_ptr<SourceReader> source, const ReaderOptions& options);
    const VolumeInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mSource->source(); }
    /// A windowed region is read from the source in pieces of at most kPieceBytes (or a row).
    bool readsRegions() const override { return mSource->readsRegions(); }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;
    /// The source's known value where samples pass through unchanged (uint8, uint16).
    std::optional<uint32_t> knownValue(const Box3i& box) const override;

    /// The default window of a source: its 0.1 and 99.9 percentile values.
    static std::array<double, 2> percentileWindow(SourceReader& source);

    /// The most source bytes a windowed region read holds at a time (at least one row).
    static constexpr uint64_t kPieceBytes = uint64_t{4} << 20;

  private:
    // Windows n source samples at src into out (stored samples).
    void mapSamples(const std::byte* src, size_t n, std::byte* out) const;

    std::unique_ptr<SourceReader> mSource;
    VolumeInfo mInfo;
    bool mPassThrough = true;
    double mLo = 0, mHi = 1;
    std::vector<uint16_t> mLut;  // 8/16-bit sources: stored value per raw sample
    LazyBuffer mSlice;
};

std::unique_ptr<VolumeReader> toVolumeReader(std::unique_ptr<SourceReader> source,
                                             const ReaderOptions& options);

}  // namespace voxwall::io
