// voxwall/io/DicomSeriesReader.h — a DICOM series: a folder of single-frame slices, or one
// (single- or multi-frame) file (GDCM).
//
// Slices are ordered by Image Position (Patient) along the slice normal (the cross product of
// the Image Orientation cosines), not by file name; without positions, by Instance Number.
// Spacing: Pixel Spacing for x/y, the median distance between positions for z. Rescale
// slope/intercept are the value mapping (per-slice values that differ are applied here, giving
// float samples). Signed 8/12/16-bit and unsigned samples (Bits Stored < Bits Allocated: masked
// or sign-extended). Colour (planar configuration 0 or 1): every channel, voxel-interleaved, or
// those options.channels names. A folder with several series needs options.series (Series
// Instance UID); the error lists them. One multi-frame file (Enhanced MR/CT/PET, RT Dose, NM, US
// cine) is a volume of its frames sorted by position; several stacks, time points or
// orientations (a localizer) are listed, options.volume picks one (docs/FORMATS.md, "DICOM").
// GDCM is not linked into voxwall: it is the module libvoxwall_gdcm.so, loaded on the first
// DICOM input (src/io/DicomGdcm.h says why).
#pragma once

#include <vector>

#include "voxwall/io/ReadLimits.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class DicomSeriesReader final : public SourceReader {
  public:
    /// `input` is a folder (every DICOM file in it) or one DICOM file (a one-slice series).
    DicomSeriesReader(const std::filesystem::path& input, const ReaderOptions& options);
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mInput; }

    /// "DICM" at byte 128 (the DICOM Part 10 preamble).
    static bool looksLike(const std::filesystem::path& path);

  private:
    struct Slice {
        std::filesystem::path file;
        uint32_t frame = 0;  // of a multi-frame file
        double slope = 1, intercept = 0;
    };
    std::filesystem::path mInput;
    std::vector<Slice> mSlices;
    std::vector<std::filesystem::path> mFiles;  // of mSlices, for messages
    SourceInfo mInfo;
    ScalarType mStored = ScalarType::UInt16;  // sample type in the files
    int mChannels = 1;                        // samples per pixel in the files
    std::vector<int> mSelected;               // the channels read, in output order
    uint32_t mFramesPerFile = 1;              // frames of the (one) multi-frame file, else 1
    bool mPerSliceRescale = false;            // samples become float32 values
    LazyBuffer mCache;                        // decoded slices [mCacheZ0, mCacheZ0 + mCacheCount)
    int64_t mCacheZ0 = 0, mCacheCount = 0;
};

}  // namespace voxwall::io
