// FrameState.cpp — frame states as JSON (small, versionless between nodes of one build).
#include "voxwall/node/FrameState.h"

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::node {

nlohmann::json transferFunctionToJson(const render::TransferFunction& tf) {
    nlohmann::json lut = nlohmann::json::array();
    for (const auto& e : tf.lut()) lut.push_back({e[0], e[1], e[2], e[3]});
    nlohmann::json j{{"name", tf.name()}, {"lut", std::move(lut)}};
    if (tf.window()) j["window"] = {(*tf.window())[0], (*tf.window())[1]};
    return j;
}

render::TransferFunction transferFunctionFromJson(const nlohmann::json& j) {
    // One point per table entry at the entry's own position: TransferFunction rebuilds the
    // table by linear interpolation at exactly those positions, so the table comes back as sent.
    const auto& lut = j.at("lut");
    std::vector<render::TransferFunction::Point> points;
    points.reserve(lut.size());
    const double n = double(lut.size() > 1 ? lut.size() - 1 : 1);
    for (size_t i = 0; i < lut.size(); ++i)
        points.push_back({double(i) / n, lut[i][0].get<float>(), lut[i][1].get<float>(),
                          lut[i][2].get<float>(), lut[i][3].get<float>()});
    render::TransferFunction tf(j.at("name").get<std::string>(), std::move(points));
    if (j.contains("window"))
        tf.setWindow(j["window"][0].get<double>(), j["window"][1].get<double>());
    return tf;
}

nlohmann::json FrameState::toJson() const {
    nlohmann::json j{{"frame", frame},        {"view", view.toJson()}, {"interacting", interacting},
                     {"target", targetLevel}, {"wait", waitForLoads},  {"quit", quit}};
    if (tf) j["tf"] = transferFunctionToJson(*tf);
    if (method) j["method"] = render::methodName(*method);
    if (mode) j["mode"] = render::modeName(*mode);
    if (fallbackBudget) j["fallback_budget"] = *fallbackBudget;
    if (channels)
        j["channels"] = {{"visible", channels->visible},
                         {"active", channels->active},
                         {"blend", render::blendName(channels->blend)}};
    return j;
}

FrameState FrameState::fromJson(const nlohmann::json& j) {
    try {
        FrameState s;
        s.frame = j.at("frame").get<int64_t>();
        s.view = view::ViewParams::fromJson(j.at("view"), "frame state");
        s.interacting = j.at("interacting").get<bool>();
        s.targetLevel = j.at("target").get<int>();
        s.waitForLoads = j.at("wait").get<bool>();
        s.quit = j.at("quit").get<bool>();
        if (j.contains("tf")) s.tf = transferFunctionFromJson(j["tf"]);
        if (j.contains("method")) {
            s.method = render::parseMethod(j["method"].get<std::string>());
            if (!s.method)
                throw FormatError("frame state from the front-end names an unknown method");
        }
        if (j.contains("mode")) {
            s.mode = render::parseMode(j["mode"].get<std::string>());
            if (!s.mode) throw FormatError("frame state from the front-end names an unknown mode");
        }
        if (j.contains("fallback_budget")) s.fallbackBudget = j["fallback_budget"].get<uint64_t>();
        if (j.contains("channels")) {
            const auto& c = j["channels"];
            ChannelView v;
            v.visible = c.at("visible").get<uint32_t>();
            v.active = c.at("active").get<int>();
            const auto blend = render::parseBlend(c.at("blend").get<std::string>());
            if (v.visible >= (1u << ChannelView::kMaxChannels) || v.active < 0 ||
                v.active >= ChannelView::kMaxChannels || !blend)
                throw FormatError("frame state from the front-end has bad channel settings");
            v.blend = *blend;
            s.channels = v;
        }
        return s;
    } catch (const nlohmann::json::exception& e) {
        throw FormatError(fmt::format("frame state from the front-end is malformed: {}", e.what()));
    }
}

FrameState FrameState::parse(std::string_view bytes) {
    return fromJson(parseJson(bytes, "frame state from the front-end"));
}

}  // namespace voxwall::node
