// TiffLayout.h — how the pages of a multi-page TIFF map to channels, z and time (io-internal).
//
// A plain TIFF is one page per z. ImageJ hyperstacks say `channels=`, `slices=`, `frames=` in
// their ImageDescription and store the pages c fastest, then z, then t. OME-TIFF puts OME-XML in
// the first page's ImageDescription: Pixels SizeC/SizeZ/SizeT and a DimensionOrder (XYZCT:
// z fastest, ...), optionally TiffData elements mapping planes to pages (IFDs).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace voxwall::io {

struct TiffStackLayout {
    std::string kind;          ///< "ImageJ hyperstack" or "OME-TIFF", for messages
    int64_t c = 1, z = 1, t = 1;  ///< channels stored as pages, slices, time points
    /// The plane order after XY, fastest first, as three letters ('C', 'Z', 'T').
    std::array<char, 3> order{'C', 'Z', 'T'};
    /// OME TiffData: page of each plane (linear in `order`), -1 where none; empty: plane i is
    /// page first + i.
    std::vector<int64_t> planePage;
    int64_t first = 0;
    std::optional<std::array<double, 3>> spacingMm;  ///< OME physical sizes, in mm
    std::vector<std::string> names;                  ///< channel names (OME), may be empty
    std::vector<std::optional<std::array<uint8_t, 3>>> colours;  ///< channel colours (OME)
    std::string found;  ///< what the description says, for messages

    /// The page of (c, z, t); -1 when no page holds it.
    int64_t page(int64_t ci, int64_t zi, int64_t ti) const;
};

/// The layout an ImageJ or OME description gives, or nullopt for any other description (a plain
/// stack). `pages` full-resolution pages of `spp` samples of width x height; `fileName` is the
/// file's own name (OME TiffData may name others). FormatError naming `path` when the
/// description is one of these but does not match the pages: never a guess.
std::optional<TiffStackLayout> tiffStackLayout(const std::filesystem::path& path,
                                               std::string_view description, int64_t pages,
                                               int spp, int64_t width, int64_t height);

}  // namespace voxwall::io
