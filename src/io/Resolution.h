// Resolution.h — one rule for the pixel size a PNG pHYs chunk or a TIFF X/YResolution records.
//
// Both formats store pixels per unit (PNG: per metre or unitless; TIFF: per inch, per centimetre
// or unitless). Tools that know nothing of the image write a display default there: 72 or 96
// pixels per inch (PNG 2835 or 3780 per metre, libpng/ImageMagick/GIMP/Photoshop defaults). So:
// - no unit (aspect ratio only): unknown;
// - 72 or 96 per inch, within 0.5 % (in whatever unit it is written): unknown (display default);
// - anything else: a physical pixel size, 25.4 mm / (pixels per inch).
// "Unknown" leaves the spacing at 1 (docs/FORMATS.md, "Spacing").
#pragma once

#include <cmath>
#include <optional>

namespace voxwall::io {

enum class ResolutionUnit { None, Inch, Centimetre, Metre };

/// The pixel size in mm for `perUnit` pixels per `unit`, or nullopt when the rule says unknown.
inline std::optional<double> pixelSizeMm(double perUnit, ResolutionUnit unit) {
    if (!(perUnit > 0) || !std::isfinite(perUnit) || unit == ResolutionUnit::None)
        return std::nullopt;
    const double mmPerUnit = unit == ResolutionUnit::Inch         ? 25.4
                             : unit == ResolutionUnit::Centimetre ? 10.0
                                                                  : 1000.0;
    const double perInch = perUnit * 25.4 / mmPerUnit;
    for (const double display : {72.0, 96.0})
        if (std::abs(perInch - display) <= 0.005 * display) return std::nullopt;
    return mmPerUnit / perUnit;
}

}  // namespace voxwall::io
