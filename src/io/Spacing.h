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

/// FormatError naming `file` unless every size is finite, above 0 and at least the smallest
/// normal float, and dims[a] * spacing[a] is below the largest float.
void checkSpacing(const std::filesystem::path& file, const Vec3i& dims,
                  const std::array<double, 3>& spacing);

}  // namespace voxwall::io
