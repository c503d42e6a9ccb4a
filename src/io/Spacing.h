// Spacing.h — length units and the one check every reader's voxel size passes (io-internal).
//
// Readers take a voxel size from their headers (NIfTI pixdim, NRRD spacings, TIFF resolution,
// ImageJ spacing=, OME PhysicalSize, OME-Zarr scale). Whatever the format, what reaches the
// converter is three finite sizes above 0 whose extent (dims x size) is finite in float, the
// type the renderer computes in: openVolume refuses anything else naming the file.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string_view>

#include "voxwall/core/Vec3.h"

namespace voxwall::io {

/// Millimetres in one `unit`: OME's UnitsLength symbols ("µm", "nm", "Å", "in", ...) and NGFF's
/// UDUNITS names ("micrometer", "inch", ...); nullopt for anything that is no length ("pixel").
std::optional<double> lengthUnitMm(std::string_view unit);

/// A voxel size a header gives (`field`, along `axis` 'x', 'y' or 'z'), in the header's unit: a
/// size above 0 as it is; a negative one's magnitude, with a warning line naming the file (its sign
/// is an orientation, not a size); FormatError naming the file and the field for 0, NaN or an
/// infinity. The one rule every reader applies to a size its file states.
double statedSize(const std::filesystem::path& file, std::string_view field, char axis, double v);

/// The documented default for a size a file says it does not know (`what`: "pixdim[1] = 0",
/// "spacings nan", a DICOM "Pixel Spacing 0"): 1 mm, with a warning line naming the file.
double unknownSize(const std::filesystem::path& file, std::string_view what, char axis);

/// FormatError naming `file` unless every size is finite, above 0 and at least the smallest
/// normal float, and dims[a] * spacing[a] is below the largest float.
void checkSpacing(const std::filesystem::path& file, const Vec3i& dims,
                  const std::array<double, 3>& spacing);

}  // namespace voxwall::io
