// TransferFunction.cpp — presets, lookup table building and the two file formats.
#include "voxwall/render/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"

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

TransferFunction TransferFunction::loadParaView(const std::filesystem::path& path) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(readTextFile(path));
    } catch (const nlohmann::json::exception& e) {
        fail<FormatError>(path, "not JSON: {}", e.what());
    }
    // ParaView exports a list of colour maps; take the first.
    if (j.is_array()) {
        if (j.empty()) fail<FormatError>(path, "empty list of colour maps");
        j = j.front();
    }
    if (!j.is_object() || !j.contains("RGBPoints") || !j["RGBPoints"].is_array())
        fail<FormatError>(path, "not a ParaView colour map: no \"RGBPoints\" array");
    auto numbers = [&](const char* key, size_t stride) {
        std::vector<double> v;
        for (const auto& e : j[key]) {
            if (!e.is_number()) fail<FormatError>(path, "\"{}\" holds a non-number", key);
            v.push_back(e.get<double>());
        }
        if (v.empty() || v.size() % stride != 0)
            fail<FormatError>(path, "\"{}\" has {} numbers, not a multiple of {}", key, v.size(),
                              stride);
        return v;
    };
    const auto rgb = numbers("RGBPoints", 4);
    std::vector<double> alpha;
    if (j.contains("Points")) alpha = numbers("Points", 4);
    const double x0 = rgb.front(), x1 = rgb[rgb.size() - 4];
    auto colourAt = [&](double x, size_t c) {
        // Piecewise linear in the RGB points (c = 1..3).
        if (x <= rgb[0]) return rgb[c];
        for (size_t i = 4; i < rgb.size(); i += 4)
            if (x <= rgb[i]) {
                const double t =
                    rgb[i] > rgb[i - 4] ? (x - rgb[i - 4]) / (rgb[i] - rgb[i - 4]) : 1.0;
                return rgb[i - 4 + c] + t * (rgb[i + c] - rgb[i - 4 + c]);
            }
        return rgb[rgb.size() - 4 + c];
    };
    auto alphaAt = [&](double x) {
        if (alpha.empty()) return x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;  // ParaView's default ramp
        if (x <= alpha[0]) return alpha[1];
        for (size_t i = 4; i < alpha.size(); i += 4)
            if (x <= alpha[i]) {
                const double t =
                    alpha[i] > alpha[i - 4] ? (x - alpha[i - 4]) / (alpha[i] - alpha[i - 4]) : 1.0;
                return alpha[i - 3] + t * (alpha[i + 1] - alpha[i - 3]);
            }
        return alpha[alpha.size() - 3];
    };
    // Sample every knot of both functions, so the table is exact at each.
    std::vector<double> xs;
    for (size_t i = 0; i < rgb.size(); i += 4) xs.push_back(rgb[i]);
    for (size_t i = 0; i < alpha.size(); i += 4) xs.push_back(std::clamp(alpha[i], x0, x1));
    std::sort(xs.begin(), xs.end());
    std::vector<Point> pts;
    for (double x : xs)
        pts.push_back({x, float(colourAt(x, 1)), float(colourAt(x, 2)), float(colourAt(x, 3)),
                       float(std::clamp(alphaAt(x), 0.0, 1.0))});
    std::string name = j.value("Name", path.stem().string());
    TransferFunction tf(name, std::move(pts));
    if (x1 > 1.0 && x1 > x0) tf.setWindow(x0, x1);
    return tf;
}

TransferFunction TransferFunction::load1dt(const std::filesystem::path& path) {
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
    // No telling extension: JSON starts with [ or {.
    const std::string text = readTextFile(path);
    const size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && (text[first] == '[' || text[first] == '{'))
        return loadParaView(path);
    return load1dt(path);
}

}  // namespace voxwall::render
