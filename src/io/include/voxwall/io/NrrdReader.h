// voxwall/io/NrrdReader.h — NRRD (teem's "nearly raw raster data"): `.nrrd` with the data
// attached, or a detached `.nhdr` header naming its data file.
//
// Encodings raw and gzip; either endianness; types int8..uint32, float, double. Axes: 2 or 3
// spatial axes, optionally a leading non-spatial axis (kinds RGB-color, vector, ..., or a space
// direction of "none") taken as channels: all of them, or those options.channels names (kind
// RGB-color/RGBA-color of uint8 is `rgb`/`rgba`, anything else `multichannel`), and a trailing 4th
// axis taken as volumes (options.volume). Spacing from "space directions" (vector lengths) or
// "spacings".
#pragma once

#include "voxwall/io/StreamedReader.h"

namespace voxwall::io {

class NrrdReader final : public StreamedReader {
  public:
    NrrdReader(const std::filesystem::path& path, const ReaderOptions& options);
    static bool looksLike(const std::filesystem::path& path);
};

}  // namespace voxwall::io
