// Spacing.cpp — length units shared by OME-TIFF and OME-Zarr, and the spacing bound.
#include "Spacing.h"

#include <cmath>
#include <limits>
#include <map>
#include <string>

#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"

namespace voxwall::io {

std::optional<double> lengthUnitMm(std::string_view unit) {
    static const std::map<std::string, double, std::less<>> kUnits = {
        // NGFF (UDUNITS-2 names).
        {"angstrom", 1e-7},
        {"attometer", 1e-15},
        {"centimeter", 10.0},
        {"decimeter", 100.0},
        {"exameter", 1e21},
        {"femtometer", 1e-12},
        {"foot", 304.8},
        {"gigameter", 1e12},
        {"hectometer", 1e5},
        {"inch", 25.4},
        {"kilometer", 1e6},
        {"megameter", 1e9},
        {"meter", 1000.0},
        {"micrometer", 1e-3},
        {"mile", 1609344.0},
        {"millimeter", 1.0},
        {"nanometer", 1e-6},
        {"parsec", 3.0857e19},
        {"petameter", 1e18},
        {"picometer", 1e-9},
        {"terameter", 1e15},
        {"yard", 914.4},
        {"yoctometer", 1e-21},
        {"yottameter", 1e27},
        {"zeptometer", 1e-18},
        {"zettameter", 1e24},
        {"micron", 1e-3},
        // OME UnitsLength symbols (and the spellings writers use for micrometres).
        {"Ym", 1e27},
        {"Zm", 1e24},
        {"Em", 1e21},
        {"Pm", 1e18},
        {"Tm", 1e15},
        {"Gm", 1e12},
        {"Mm", 1e9},
        {"km", 1e6},
        {"hm", 1e5},
        {"dam", 1e4},
        {"m", 1000.0},
        {"dm", 100.0},
        {"cm", 10.0},
        {"mm", 1.0},
        {"\xC2\xB5m", 1e-3},  // µ (micro sign)
        {"\xCE\xBCm", 1e-3},  // μ (Greek mu)
        {"um", 1e-3},
        {"nm", 1e-6},
        {"pm", 1e-9},
        {"fm", 1e-12},
        {"am", 1e-15},
        {"zm", 1e-18},
        {"ym", 1e-21},
        {"\xC3\x85", 1e-7},      // Å
        {"\xE2\x84\xAB", 1e-7},  // Å (angstrom sign)
        {"thou", 0.0254},
        {"li", 25.4 / 12.0},
        {"in", 25.4},
        {"ft", 304.8},
        {"yd", 914.4},
        {"mi", 1609344.0},
        {"ua", 1.495978707e14},
        {"ly", 9.4607304725808e18},
        {"pc", 3.0857e19},
        {"pt", 25.4 / 72.0}};
    const auto it = kUnits.find(unit);
    if (it == kUnits.end()) return std::nullopt;
    return it->second;
}

double statedSize(const std::filesystem::path& file, std::string_view field, char axis, double v) {
    if (!std::isfinite(v) || v == 0)
        fail<FormatError>(file, "{} = {} along {} is not a voxel size", field, v, axis);
    if (v < 0)
        spdlog::warn("{}: {} = {} along {} is negative: its size {} taken", file.string(), field, v,
                     axis, -v);
    return std::abs(v);
}

double unknownSize(const std::filesystem::path& file, std::string_view what, char axis) {
    spdlog::warn("{}: {} is no voxel size: {} taken as 1 mm", file.string(), what, axis);
    return 1.0;
}

void checkSpacing(const std::filesystem::path& file, const Vec3i& dims,
                  const std::array<double, 3>& spacing) {
    constexpr double kMin = double(std::numeric_limits<float>::min());
    constexpr double kMax = double(std::numeric_limits<float>::max());
    for (int a = 0; a < 3; ++a) {
        const double s = spacing[size_t(a)];
        const char axis = "xyz"[a];
        if (!std::isfinite(s) || !(s >= kMin))
            fail<FormatError>(file, "voxel size {} mm along {} is not a size above 0", s, axis);
        if (!(s * double(std::max<int64_t>(dims[a], 1)) < kMax))
            fail<FormatError>(file,
                              "voxel size {} mm along {} gives an extent of {} voxels that is not "
                              "finite in float",
                              s, axis, dims[a]);
    }
}

}  // namespace voxwall::io
