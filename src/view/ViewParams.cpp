// ViewParams: validation and the view file format (docs/WALLS.md).
#include "voxwall/view/ViewParams.h"

#include <cmath>
#include <set>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::view {

namespace fs = std::filesystem;
using nlohmann::json;

const char* projectionName(Projection p) {
    return p == Projection::Perspective ? "perspective" : "orthographic";
}

std::optional<Projection> parseProjection(const std::string& text) {
    if (text == "ortho" || text == "orthographic") return Projection::Orthographic;
    if (text == "perspective" || text == "persp") return Projection::Perspective;
    return std::nullopt;
}

void ViewParams::validate(const std::string& where) const {
    auto finite = [](glm::dvec3 v) {
        return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
    };
    if (!(zoom > 0) || !std::isfinite(zoom))
        throw ValueError(fmt::format("{}: zoom must be a positive number (got {})", where, zoom));
    if (!finite(rotateDeg)) throw ValueError(fmt::format("{}: rotation must be finite", where));
    if (!finite(pan)) throw ValueError(fmt::format("{}: pan must be finite", where));
    if (!finite(scale) || !(scale.x > 0 && scale.y > 0 && scale.z > 0))
        throw ValueError(fmt::format("{}: scale must be positive on every axis", where));
    if (eye && (!finite(*eye) || !(eye->z > 0)))
        throw ValueError(
            fmt::format("{}: the eye must be in front of the wall (z > 0 metres)", where));
    if (channels) {
        for (size_t i = 0; i < channels->size(); ++i)
            if ((*channels)[i] < 0 || (*channels)[i] > 15 ||
                (i > 0 && (*channels)[i] <= (*channels)[i - 1]))
                throw ValueError(fmt::format(
                    "{}: channels must be ascending channel numbers 0..15 without repeats", where));
        if (channels->empty())
            throw ValueError(fmt::format("{}: channels must name at least one channel", where));
    }
    if (blend && *blend != "additive" && *blend != "max")
        throw ValueError(fmt::format("{}: blend must be \"additive\" or \"max\"", where));
}

json ViewParams::toJson() const {
    json j;
    j["format"] = "voxwall-view";
    j["projection"] = projectionName(projection);
    j["rotate"] = {rotateDeg.x, rotateDeg.y, rotateDeg.z};
    j["zoom"] = zoom;
    j["scale"] = {scale.x, scale.y, scale.z};
    j["pan"] = {pan.x, pan.y, pan.z};
    if (eye) j["eye"] = {eye->x, eye->y, eye->z};
    if (channels) j["channels"] = *channels;
    if (blend) j["blend"] = *blend;
    return j;
}

ViewParams ViewParams::fromJson(const json& j, const fs::path& where) {
    if (!j.is_object()) fail<FormatError>(where, "a view file must be a JSON object");
    static const std::set<std::string> known = {"format", "projection", "rotate",   "zoom", "scale",
                                                "pan",    "eye",        "channels", "blend"};
    for (auto it = j.begin(); it != j.end(); ++it)
        if (!known.count(it.key())) fail<FormatError>(where, "unknown key '{}'", it.key());
    auto vec = [&](const char* key, size_t minSize, size_t maxSize) {
        const json& a = j.at(key);
        bool ok = a.is_array() && a.size() >= minSize && a.size() <= maxSize;
        for (size_t i = 0; ok && i < a.size(); ++i) ok = a[i].is_number();
        if (!ok)
            fail<FormatError>(where, "'{}' must be an array of {} numbers", key,
                              minSize == maxSize ? fmt::format("{}", minSize)
                                                 : fmt::format("{} or {}", minSize, maxSize));
        glm::dvec3 v(0.0);
        for (size_t i = 0; i < a.size(); ++i) v[int(i)] = a[i].get<double>();
        return v;
    };
    ViewParams p;
    if (j.contains("format") && j["format"] != "voxwall-view")
        fail<FormatError>(where, "'format' must be \"voxwall-view\"");
    if (j.contains("projection")) {
        const auto proj = j["projection"].is_string()
                              ? parseProjection(j["projection"].get<std::string>())
                              : std::nullopt;
        if (!proj)
            fail<FormatError>(where, "'projection' must be \"orthographic\" or \"perspective\"");
        p.projection = *proj;
    }
    if (j.contains("rotate")) p.rotateDeg = vec("rotate", 3, 3);
    if (j.contains("scale")) p.scale = vec("scale", 3, 3);
    if (j.contains("pan")) p.pan = vec("pan", 2, 3);
    if (j.contains("eye")) p.eye = vec("eye", 3, 3);
    if (j.contains("zoom")) {
        if (!j["zoom"].is_number()) fail<FormatError>(where, "'zoom' must be a number");
        p.zoom = j["zoom"].get<double>();
    }
    if (j.contains("channels")) {
        const json& a = j["channels"];
        bool ok = a.is_array() && a.size() <= 16;
        for (size_t i = 0; ok && i < a.size(); ++i) ok = a[i].is_number_integer();
        if (!ok) fail<FormatError>(where, "'channels' must be a list of channel numbers");
        p.channels = a.get<std::vector<int>>();
    }
    if (j.contains("blend")) {
        if (!j["blend"].is_string()) fail<FormatError>(where, "'blend' must be a string");
        p.blend = j["blend"].get<std::string>();
    }
    try {
        p.validate(where.string());
    } catch (const ValueError& e) {
        throw FormatError(e.what());
    }
    return p;
}

ViewParams ViewParams::load(const fs::path& path) {
    return fromJson(readJsonFile(path, kJsonHandWritten), path);
}

}  // namespace voxwall::view
