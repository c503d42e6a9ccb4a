// voxwall/render/TransferFunction.h — 1D RGBA transfer functions: presets, window/level, and
// ParaView colour-map JSON / ImageVis3D .1dt files.
//
// Convention: the lookup table is indexed by u in [0, 1], the position of a sample inside the
// window [lo, hi] (stored sample values; u = (v - lo) / (hi - lo), clamped). Colours are linear
// RGB in [0, 1]. Alpha is the opacity of a slab one *opacity unit* thick (RenderParams), not of a
// sample: the renderers correct it for their step length, so every level and method looks alike.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace voxwall::render {

class TransferFunction {
  public:
    static constexpr int kLutSize = 1024;
    /// The most points a ParaView map's RGBPoints or Points may hold (as a .1dt's entries).
    static constexpr size_t kMaxParaViewPoints = size_t{1} << 20;

    struct Point {
        double x;  ///< position; in [0, 1] for presets
        float r, g, b, a;
    };

    /// The gray ramp.
    TransferFunction();
    /// Piecewise linear through points sorted by x (x rescaled to [0, 1] over their range).
    TransferFunction(std::string name, std::vector<Point> points);

    /// A built-in: gray, ct-bone, ct-soft, mri, hot. ValueError listing them otherwise.
    static TransferFunction preset(std::string_view name);
    static std::vector<std::string> presetNames();
    /// ParaView colour map JSON ("RGBPoints": x,r,g,b,...; optional "Points": x,a,mid,sharp,...).
    /// x up to 1 is taken as relative to the window; larger x as stored values, which then also
    /// set the window. Knots are sorted by x, as ParaView does; at most kMaxParaViewPoints each,
    /// read in O(N log N). FormatError naming the file otherwise.
    static TransferFunction loadParaView(const std::filesystem::path& path);
    /// ImageVis3D .1dt: a count N, then N lines "r g b a" in [0, 1]; entry i is stored value i,
    /// so the window becomes [0, N-1]. FormatError naming the file and line otherwise.
    static TransferFunction load1dt(const std::filesystem::path& path);
    /// A preset name, else a .json / .1dt file (IoError if it does not exist).
    static TransferFunction resolve(const std::string& presetOrFile);

    const std::string& name() const { return mName; }
    /// kLutSize entries RGBA over u in [0, 1].
    const std::vector<std::array<float, 4>>& lut() const { return mLut; }
    /// Linear lookup at u (clamped).
    std::array<float, 4> sample(double u) const;
    /// Largest alpha over u in [u0, u1] (clamped), for empty-space skipping.
    float maxAlpha(double u0, double u1) const;
    /// Smallest u whose alpha reaches half the table's largest alpha (the default iso value).
    double halfOpacityPoint() const;

    /// ParaView colour-map JSON of the table over [lo, hi] (stored values): 256 RGB and opacity
    /// points, so that other tools (VTK, ParaView) can render with the same function.
    nlohmann::json toParaView(double lo, double hi) const;

    /// Multiplies every alpha by s (clamped to 1).
    void scaleOpacity(double s);

    /// Window [lo, hi] in stored sample values; nullopt = the renderer uses the data range.
    const std::optional<std::array<double, 2>>& window() const { return mWindow; }
    void setWindow(double lo, double hi);
    /// Radiology's window width / level (centre).
    void setWindowLevel(double width, double level) {
        setWindow(level - width / 2, level + width / 2);
    }

  private:
    void build(std::vector<Point> points);

    std::string mName;
    std::vector<std::array<float, 4>> mLut;
    std::optional<std::array<double, 2>> mWindow;
};

}  // namespace voxwall::render
