// CameraPath.cpp — parsing camera paths and interpolating their views.
#include "voxwall/node/CameraPath.h"

#include <cmath>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::node {

namespace {

template <class T>
T lerp(const T& a, const T& b, double t) {
    return a + (b - a) * t;
}

/// The keys of `over` on top of `base`'s JSON, parsed as a view.
view::ViewParams overlay(const view::ViewParams& base, const nlohmann::json& over,
                         const std::string& where) {
    if (!over.is_object()) throw FormatError(fmt::format("{}: a view must be an object", where));
    if (over.contains("channels") || over.contains("blend"))
        throw FormatError(
            fmt::format("{}: channels and blend are set for the whole path "
                        "(`channels`, `blend` or the `view` file), not per view",
                        where));
    nlohmann::json j = base.toJson();
    for (const auto& [k, v] : over.items()) j[k] = v;
    return view::ViewParams::fromJson(j, where);
}

/// A segment's frame count: a whole number in 1..kMaxFrames, checked as a double so that 1e20
/// is not converted to an int first.
int framesOf(const nlohmann::json& v, const std::string& at, const char* key) {
    const double d = v.is_number() ? v.get<double>() : 0;
    if (!v.is_number() || !(d >= 1 && d <= CameraPath::kMaxFrames) || d != std::floor(d))
        throw FormatError(fmt::format("{}: '{}' is {}, not a whole number of frames in 1..{}", at,
                                      key, v.dump().substr(0, 40), CameraPath::kMaxFrames));
    return int(d);
}

}  // namespace

view::ViewParams CameraSegment::viewAt(int i) const {
    if (frames <= 1 || !interacting) return i <= 0 ? from : to;
    const double t = double(i) / double(frames - 1);
    view::ViewParams v = from;
    v.rotateDeg = lerp(from.rotateDeg, to.rotateDeg, t);
    v.zoom = lerp(from.zoom, to.zoom, t);
    v.scale = lerp(from.scale, to.scale, t);
    v.pan = lerp(from.pan, to.pan, t);
    if (from.eye && to.eye) v.eye = lerp(*from.eye, *to.eye, t);
    return v;
}

CameraPath CameraPath::fromJson(const nlohmann::json& j, const view::ViewParams& base,
                                const std::filesystem::path& where) {
    const nlohmann::json* list = &j;
    if (j.is_object() && j.contains("segments")) list = &j["segments"];
    if (!list->is_array() || list->empty())
        throw FormatError(fileMessage(where, "a camera path is a non-empty list of segments"));
    CameraPath path;
    view::ViewParams current = base;
    int64_t total = 0;
    for (size_t i = 0; i < list->size(); ++i) {
        const auto& s = (*list)[i];
        const std::string at = fileMessage(where, fmt::format("segment {}", i));
        if (!s.is_object()) throw FormatError(at + ": not an object");
        for (const auto& [k, v] : s.items())
            if (k != "view" && k != "to" && k != "interacting" && k != "frames" && k != "until" &&
                k != "max_frames")
                throw FormatError(fmt::format(
                    "{}: unknown key '{}' (view, to, interacting, frames, until, max_frames)", at,
                    k));
        CameraSegment seg;
        try {
            seg.interacting = s.value("interacting", false);
            seg.from = s.contains("view") ? overlay(current, s["view"], at + " view") : current;
            seg.to = s.contains("to") ? overlay(seg.from, s["to"], at + " to") : seg.from;
            if (s.contains("until")) {
                if (s["until"] != "refined")
                    throw FormatError(at + ": 'until' can only be \"refined\"");
                if (seg.interacting)
                    throw FormatError(at + ": 'until: refined' needs a still segment");
                if (s.contains("frames"))
                    throw FormatError(at + ": give 'frames' or 'until', not both");
                seg.untilRefined = true;
                seg.frames =
                    s.contains("max_frames") ? framesOf(s["max_frames"], at, "max_frames") : 1000;
            } else {
                seg.frames = s.contains("frames") ? framesOf(s["frames"], at, "frames") : 1;
            }
        } catch (const nlohmann::json::exception& e) {
            throw FormatError(fmt::format("{}: {}", at, e.what()));
        }
        total += seg.frames;
        if (total > kMaxFrames)
            throw FormatError(fileMessage(
                where, fmt::format("segments 0..{} ask for {} frames, more than the {} a camera "
                                   "path may have (each frame writes two PNG files)",
                                   i, total, kMaxFrames)));
        if (!seg.interacting && s.contains("to"))
            throw FormatError(at +
                              ": only an interacting segment can move ('to'); a still one refines");
        current = seg.to;
        path.mSegments.push_back(std::move(seg));
    }
    return path;
}

CameraPath CameraPath::load(const std::filesystem::path& file, const view::ViewParams& base) {
    return fromJson(readJsonFile(file), base, file);
}

CameraPath CameraPath::single(const view::ViewParams& v) {
    CameraPath path;
    CameraSegment seg;
    seg.from = seg.to = v;
    path.mSegments.push_back(seg);
    return path;
}

}  // namespace voxwall::node
