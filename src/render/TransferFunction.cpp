// TransferFunction.cpp — presets, lookup table building and the two file formats.
#include "voxwall/render/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <span>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::render {

namespace {

using P = TransferFunction::Point;

struct Preset {
    const char* name;
    std::vector<P> points;
};

// Alpha per opacity unit (1/256 of the volume's longest edge by default), tuned by looking at the
// MRI head and the phantom: low enough that inner structure shows through outer layers.
const std::vector<Preset>& presets() {
    static const std::vector<Preset> all = {
        {"gray", {{0.0, 0, 0, 0, 0}, {1.0, 1, 1, 1, 0.5f}}},
        {"hot",
         {{0.0, 0, 0, 0, 0},
          {0.35, 0.9f, 0, 0, 0.05f},
          {0.7, 1, 0.8f, 0, 0.3f},
          {1.0, 1, 1, 1, 0.6f}}},
        {"ct-bone",
         {{0.0, 0, 0, 0, 0},
          {0.40, 0.8f, 0.6f, 0.4f, 0},
          {0.55, 0.95f, 0.85f, 0.7f, 0.4f},
          {1.0, 1, 1, 0.95f, 0.9f}}},
        {"ct-soft",
         {{0.0, 0, 0, 0, 0},
          {0.12, 0.6f, 0.3f, 0.2f, 0},
          {0.25, 0.85f, 0.5f, 0.4f, 0.02f},
          {0.45, 0.9f, 0.7f, 0.6f, 0.04f},
          {0.6, 1, 0.95f, 0.85f, 0.5f},
          {1.0, 1, 1, 1, 0.8f}}},
        {"mri",
         {{0.0, 0, 0, 0, 0},
          {0.12, 0.3f, 0.15f, 0.1f, 0},
          {0.3, 0.75f, 0.5f, 0.4f, 0.03f},
          {0.6, 0.95f, 0.85f, 0.75f, 0.15f},
          {1.0, 1, 1, 1, 0.4f}}},
    };
    return all;
}

float lerp(float a, float b, double t) {
    return float(a + (b - a) * t);
}

}  // namespace

TransferFunction::TransferFunction() : TransferFunction(preset("gray")) {}

TransferFunction::TransferFunction(std::string name, std::vector<Point> points)
    : mName(std::move(name)) {
    build(std::move(points));
}

void TransferFunction::build(std::vector<Point> points) {
    VOXWALL_CHECK(!points.empty());
    std::stable_sort(points.begin(), points.end(),
                     [](const P& a, const P& b) { return a.x < b.x; });
    const double x0 = points.front().x, x1 = points.back().x;
    const double span = x1 > x0 ? x1 - x0 : 1.0;
    mLut.assign(kLutSize, {});
    size_t seg = 0;
    for (int i = 0; i < kLutSize; ++i) {
        const double x = x0 + span * i / (kLutSize - 1);
        while (seg + 1 < points.size() && points[seg + 1].x < x) ++seg;
        const P& a = points[seg];
        const P& b = points[std::min(seg + 1, points.size() - 1)];
        const double t = b.x > a.x ? std::clamp((x - a.x) / (b.x - a.x), 0.0, 1.0) : 0.0;
        mLut[size_t(i)] = {lerp(a.r, b.r, t), lerp(a.g, b.g, t), lerp(a.b, b.b, t),
                           lerp(a.a, b.a, t)};
    }
}

TransferFunction TransferFunction::preset(std::string_view name) {
    for (const auto& p : presets())
        if (name == p.name) return TransferFunction(p.name, p.points);
    throw ValueError(
        fmt::format("unknown transfer function '{}' (presets: {}; or a .json/.1dt file)", name,
                    fmt::join(presetNames(), ", ")));
}

std::vector<std::string> TransferFunction::presetNames() {
    std::vector<std::string> names;
    for (const auto& p : presets()) names.emplace_back(p.name);
    return names;
}

std::array<float, 4> TransferFunction::sample(double u) const {
    const double x = std::clamp(u, 0.0, 1.0) * (kLutSize - 1);
    const size_t i = std::min(size_t(x), size_t(kLutSize - 2));
    const double t = x - double(i);
    std::array<float, 4> out;
    for (size_t c = 0; c < 4; ++c) out[c] = lerp(mLut[i][c], mLut[i + 1][c], t);
    return out;
}

float TransferFunction::maxAlpha(double u0, double u1) const {
    u0 = std::clamp(u0, 0.0, 1.0);
    u1 = std::clamp(u1, 0.0, 1.0);
    if (u1 < u0) std::swap(u0, u1);
    // Entries just outside the range count too: the GPU interpolates between neighbours.
    const int i0 = std::max(int(std::floor(u0 * (kLutSize - 1))), 0);
    const int i1 = std::min(int(std::ceil(u1 * (kLutSize - 1))), kLutSize - 1);
    float m = 0;
    for (int i = i0; i <= i1; ++i) m = std::max(m, mLut[size_t(i)][3]);
    return m;
}

double TransferFunction::halfOpacityPoint() const {
    float m = 0;
    for (const auto& e : mLut) m = std::max(m, e[3]);
    if (m <= 0) return 0.5;
    for (int i = 0; i < kLutSize; ++i)
        if (mLut[size_t(i)][3] >= 0.5f * m) return double(i) / (kLutSize - 1);
    return 0.5;
}

nlohmann::json TransferFunction::toParaView(double lo, double hi) const {
    nlohmann::json rgb = nlohmann::json::array(), alpha = nlohmann::json::array();
    constexpr int kPoints = 256;
    for (int i = 0; i < kPoints; ++i) {
        const double u = double(i) / (kPoints - 1);
        const auto c = sample(u);
        const double x = lo + u * (hi - lo);
        for (double v : {x, double(c[0]), double(c[1]), double(c[2])}) rgb.push_back(v);
        for (double v : {x, double(c[3]), 0.5, 0.0}) alpha.push_back(v);
    }
    return nlohmann::json::array(
        {{{"Name", mName}, {"ColorSpace", "RGB"}, {"RGBPoints", rgb}, {"Points", alpha}}});
}

void TransferFunction::scaleOpacity(double s) {
    for (auto& e : mLut) e[3] = float(std::clamp(e[3] * s, 0.0, 1.0));
}

void TransferFunction::setWindow(double lo, double hi) {
    if (!(hi > lo)) throw ValueError(fmt::format("window [{}, {}] is empty", lo, hi));
    mWindow = std::array<double, 2>{lo, hi};
}

namespace {

/// One of a ParaView map's functions: knots (x, v1, v2, v3) sorted by x, as ParaView sorts the
/// nodes of a vtkColorTransferFunction / vtkPiecewiseFunction.
struct Knots {
    std::vector<std::array<double, 4>> k;

    /// Piecewise linear component c (1..3) at x; the ends extend flat. A binary search per
    /// lookup, so a map of N knots evaluates in O(N log N), not O(N^2).
    double at(double x, size_t c) const {
        if (x <= k.front()[0]) return k.front()[c];
        const auto it = std::lower_bound(k.begin() + 1, k.end(), x,
                                         [](const auto& p, double v) { return p[0] < v; });
        if (it == k.end()) return k.back()[c];
        const auto& a = *(it - 1);
        const auto& b = *it;
        const double t = b[0] > a[0] ? (x - a[0]) / (b[0] - a[0]) : 1.0;
        return a[c] + t * (b[c] - a[c]);
    }
};

/// "key": [x, v1, v2, v3, ...] as knots; FormatError naming the file unless it is an array of
/// 4 * n numbers, 1 <= n <= kMaxParaViewPoints, with v1..v3 in [0, 1] where `unitValues` (the
/// colours of RGBPoints).
Knots knotsOf(const std::filesystem::path& path, const nlohmann::json& j, const char* key,
              bool unitValues) {
    const nlohmann::json& a = j[key];
    if (!a.is_array()) fail<FormatError>(path, "\"{}\" is not an array", key);
    if (a.empty() || a.size() % 4 != 0)
        fail<FormatError>(path, "\"{}\" has {} numbers, not a multiple of 4", key, a.size());
    if (a.size() / 4 > TransferFunction::kMaxParaViewPoints)
        fail<FormatError>(path, "\"{}\" has {} points (at most {})", key, a.size() / 4,
                          TransferFunction::kMaxParaViewPoints);
    Knots out;
    out.k.resize(a.size() / 4);
    for (size_t i = 0; i < a.size(); ++i) {
        if (!a[i].is_number()) fail<FormatError>(path, "\"{}\" holds a non-number", key);
        const double v = a[i].get<double>();
        if (unitValues && i % 4 != 0 && !(v >= 0.0 && v <= 1.0))
            fail<FormatError>(path, "\"{}\" point {} has the colour value {}, outside [0, 1]", key,
                              i / 4, v);
        out.k[i / 4][i % 4] = v;
    }
    std::stable_sort(out.k.begin(), out.k.end(),
                     [](const auto& p, const auto& q) { return p[0] < q[0]; });
    return out;
}

}  // namespace

TransferFunction TransferFunction::loadParaView(const std::filesystem::path& path) {
    nlohmann::json j = readJsonFile(path, kJsonTransferFunction);
    // ParaView exports a list of colour maps; take the first.
    if (j.is_array()) {
        if (j.empty()) fail<FormatError>(path, "empty list of colour maps");
        nlohmann::json first = std::move(j.front());
        j = std::move(first);
    }
    if (!j.is_object() || !j.contains("RGBPoints"))
        fail<FormatError>(path, "not a ParaView colour map: no \"RGBPoints\" array");
    std::string name = path.stem().string();
    if (j.contains("Name")) {
        if (!j["Name"].is_string()) fail<FormatError>(path, "\"Name\" is not a string");
        name = j["Name"].get<std::string>();
    }
    const Knots rgb = knotsOf(path, j, "RGBPoints", true);
    std::optional<Knots> alpha;
    if (j.contains("Points")) alpha = knotsOf(path, j, "Points", false);
    j = nullptr;  // the numbers are copied out: free the document before the table is built
    const double x0 = rgb.k.front()[0], x1 = rgb.k.back()[0];
    auto alphaAt = [&](double x) {
        if (!alpha) return x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;  // ParaView's default ramp
        return alpha->at(x, 1);
    };
    // Sample every knot of both functions, so the table is exact at each.
    std::vector<Point> pts;
    pts.reserve(rgb.k.size() + (alpha ? alpha->k.size() : 0));
    auto add = [&](double x) {
        pts.push_back({x, float(rgb.at(x, 1)), float(rgb.at(x, 2)), float(rgb.at(x, 3)),
                       float(std::clamp(alphaAt(x), 0.0, 1.0))});
    };
    for (const auto& p : rgb.k) add(p[0]);
    if (alpha)
        for (const auto& p : alpha->k) add(std::clamp(p[0], x0, x1));
    TransferFunction tf(name, std::move(pts));
    if (x1 > 1.0 && x1 > x0) tf.setWindow(x0, x1);
    return tf;
}

TransferFunction TransferFunction::load1dt(const std::filesystem::path& path) {
    {
        // 2^20 lines of four numbers: a larger file is not a table this reader accepts.
        constexpr uint64_t kMaxBytes = uint64_t{64} << 20;
        const InputFile f(path);
        if (f.size() > kMaxBytes)
            fail<FormatError>(path, "{} bytes is larger than a .1dt table may be ({} MiB)",
                              f.size(), kMaxBytes >> 20);
    }
    std::istringstream in(readTextFile(path));
    std::string line;
    int lineNo = 0;
    auto nextLine = [&]() {
        while (std::getline(in, line)) {
            ++lineNo;
            if (line.find_first_not_of(" \t\r") != std::string::npos) return true;
        }
        return false;
    };
    if (!nextLine()) fail<FormatError>(path, "empty file, expected an ImageVis3D .1dt table");
    long count = 0;
    {
        std::istringstream ls(line);
        std::string rest;
        if (!(ls >> count) || (ls >> rest) || count < 2 || count > (1 << 20))
            fail<FormatError>(path,
                              "line {}: expected the number of entries (2..1048576), got '{}'",
                              lineNo, line);
    }
    std::vector<Point> pts;
    for (long i = 0; i < count; ++i) {
        if (!nextLine()) fail<FormatError>(path, "has {} of the {} entries it announces", i, count);
        std::istringstream ls(line);
        float c[4];
        std::string rest;
        if (!(ls >> c[0] >> c[1] >> c[2] >> c[3]) || (ls >> rest))
            fail<FormatError>(path, "line {}: expected 'r g b a', got '{}'", lineNo, line);
        for (float v : c)
            if (!(v >= 0.0f && v <= 1.0f))
                fail<FormatError>(path, "line {}: value {} is outside [0, 1]", lineNo, v);
        pts.push_back({double(i), c[0], c[1], c[2], c[3]});
    }
    if (nextLine())
        fail<FormatError>(path, "line {}: more entries than the {} announced", lineNo, count);
    TransferFunction tf(path.stem().string(), std::move(pts));
    tf.setWindow(0, double(count - 1));
    return tf;
}

TransferFunction TransferFunction::resolve(const std::string& presetOrFile) {
    for (const auto& p : presets())
        if (presetOrFile == p.name) return preset(presetOrFile);
    const std::filesystem::path path(presetOrFile);
    if (!std::filesystem::exists(path)) {
        if (path.has_extension()) fail<IoError>(path, "no such transfer function file");
        preset(presetOrFile);  // throws the list of presets
    }
    const std::string ext = path.extension().string();
    if (ext == ".1dt") return load1dt(path);
    if (ext == ".json") return loadParaView(path);
    // No telling extension: JSON starts with [ or {, within the first few KiB.
    const InputFile f(path);
    std::string text(size_t(std::min<uint64_t>(f.size(), 4096)), '\0');
    f.readAt(0, std::as_writable_bytes(std::span(text.data(), text.size())));
    const size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && (text[first] == '[' || text[first] == '{'))
        return loadParaView(path);
    return load1dt(path);
}

}  // namespace voxwall::render
