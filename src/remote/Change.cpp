// Change: a request's JSON to what it asks of the viewer, or a one-line FormatError.
#include "voxwall/remote/Change.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/ranges.h>

#include "voxwall/core/Error.h"
#include "voxwall/view/ViewParams.h"

namespace voxwall::remote {

namespace {

using nlohmann::json;
constexpr const char* kWhere = "request";

const std::set<std::string>& viewKeys() {
    static const std::set<std::string> keys = {"format", "projection", "rotate",   "zoom", "scale",
                                               "pan",    "eye",        "channels", "blend"};
    return keys;
}

double finiteNumber(const json& v, const std::string& what, double limit) {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || std::abs(v.get<double>()) > limit)
        fail<FormatError>(kWhere, "{} must be a number of at most {} in size", what, limit);
    return v.get<double>();
}

PointerEvent parsePointer(const json& e, size_t i) {
    const std::string at = fmt::format("input[{}]", i);
    if (!e.is_object()) fail<FormatError>(kWhere, "{} must be an object", at);
    for (auto it = e.begin(); it != e.end(); ++it)
        if (it.key() != "kind" && it.key() != "button" && it.key() != "pos" &&
            it.key() != "notches")
            fail<FormatError>(kWhere, "{}: unknown key '{}'", at, it.key());
    PointerEvent p;
    const std::string kind = e.contains("kind") && e["kind"].is_string() ? e["kind"] : "";
    if (kind == "press")
        p.kind = PointerEvent::Kind::Press;
    else if (kind == "release")
        p.kind = PointerEvent::Kind::Release;
    else if (kind == "move")
        p.kind = PointerEvent::Kind::Move;
    else if (kind == "wheel")
        p.kind = PointerEvent::Kind::Wheel;
    else
        fail<FormatError>(kWhere, "{}: 'kind' must be press, release, move or wheel", at);
    if (e.contains("button")) {
        if (e["button"] != "left" && e["button"] != "right")
            fail<FormatError>(kWhere, "{}: 'button' must be left or right", at);
        p.right = e["button"] == "right";
    }
    if (e.contains("pos")) {
        const json& a = e["pos"];
        if (!a.is_array() || a.size() != 2)
            fail<FormatError>(kWhere, "{}: 'pos' must be [x, y]", at);
        // Fractions of the wall area; a drag may leave it, but not by miles.
        p.x = finiteNumber(a[0], at + " pos", 10);
        p.y = finiteNumber(a[1], at + " pos", 10);
    }
    if (e.contains("notches")) p.notches = finiteNumber(e["notches"], at + " notches", 100);
    return p;
}

}  // namespace

Change parseChange(const json& j, const ChangeRules& rules) {
    if (!j.is_object()) fail<FormatError>(kWhere, "the body must be a JSON object");
    Change c;
    json view = json::object();
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& key = it.key();
        const json& v = it.value();
        if (viewKeys().count(key)) {
            view[key] = v;
        } else if (key == "tf") {
            if (!v.is_string() || std::find(rules.tfNames.begin(), rules.tfNames.end(),
                                            v.get<std::string>()) == rules.tfNames.end())
                fail<FormatError>(kWhere, "'tf' must be one of {}", fmt::join(rules.tfNames, ", "));
            c.tf = v.get<std::string>();
        } else if (key == "window") {
            if (v.is_null()) {
                c.clearWindow = true;
                continue;
            }
            if (!v.is_array() || v.size() != 2)
                fail<FormatError>(kWhere, "'window' must be [lo, hi] or null");
            const double lo = finiteNumber(v[0], "'window'", 1e12);
            const double hi = finiteNumber(v[1], "'window'", 1e12);
            if (!(lo < hi)) fail<FormatError>(kWhere, "'window' must have lo < hi");
            c.window = std::array<double, 2>{lo, hi};
        } else if (key == "opacity") {
            const double o = finiteNumber(v, "'opacity'", 100);
            if (!(o > 0)) fail<FormatError>(kWhere, "'opacity' must be in (0, 100]");
            c.opacity = o;
        } else if (key == "method") {
            c.method = v.is_string() ? render::parseMethod(v.get<std::string>()) : std::nullopt;
            if (!c.method) fail<FormatError>(kWhere, "'method' must be slice or raycast");
        } else if (key == "mode") {
            c.mode = v.is_string() ? render::parseMode(v.get<std::string>()) : std::nullopt;
            if (!c.mode) fail<FormatError>(kWhere, "'mode' must be composite, mip or iso");
        } else if (key == "reset") {
            if (!v.is_boolean()) fail<FormatError>(kWhere, "'reset' must be true or false");
            c.reset = v.get<bool>();
        } else if (key == "input") {
            if (!v.is_array() || v.size() > kMaxInputEvents)
                fail<FormatError>(kWhere, "'input' must be a list of at most {} events",
                                  kMaxInputEvents);
            for (size_t i = 0; i < v.size(); ++i) c.input.push_back(parsePointer(v[i], i));
        } else {
            fail<FormatError>(kWhere, "unknown key '{}'", key);
        }
    }
    // The view's keys as a --view file has them: the same checks, the same messages.
    (void)view::ViewParams::fromJson(view, kWhere);
    if (view.contains("channels")) {
        if (rules.channelCount <= 0)
            fail<FormatError>(kWhere, "'channels' needs a multichannel store");
        for (const auto& k : view["channels"])
            if (k.get<int>() >= rules.channelCount)
                fail<FormatError>(kWhere, "channel {} is not in this store's {} channels",
                                  k.get<int>(), rules.channelCount);
    }
    if (view.contains("blend") && rules.channelCount <= 0)
        fail<FormatError>(kWhere, "'blend' needs a multichannel store");
    c.view = std::move(view);
    return c;
}

}  // namespace voxwall::remote
