// InputScript.cpp — parsing and the per-frame event pump.
#include "voxwall/viewer/InputScript.h"

#include <fstream>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::viewer {

namespace {

glm::dvec2 point(const nlohmann::json& e, const char* key, const std::string& where) {
    const auto& p = e.at(key);
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
        throw FormatError(fmt::format("{}: \"{}\" must be [u, v]", where, key));
    return {p[0].get<double>(), p[1].get<double>()};
}

}  // namespace

InputScript InputScript::load(const std::filesystem::path& path) {
    return fromJson(readJsonFile(path), path.string());
}

InputScript InputScript::fromJson(const nlohmann::json& j, const std::string& where) {
    InputScript s;
    s.mWhere = where;
    const nlohmann::json& events = j.is_object() && j.contains("events") ? j["events"] : j;
    if (!events.is_array())
        throw FormatError(fmt::format("{}: expected {{\"events\": [...]}} or an array", where));
    for (size_t i = 0; i < events.size(); ++i) {
        const auto& e = events[i];
        const std::string at = fmt::format("{}: event {}", where, i);
        try {
            Step st;
            st.type = e.at("type").get<std::string>();
            st.after = e.value("after", 0.0);
            if (!(st.after >= 0)) throw FormatError(fmt::format("{}: \"after\" must be >= 0", at));
            if (st.type == "drag") {
                const std::string b = e.value("button", std::string("left"));
                if (b != "left" && b != "right")
                    throw FormatError(fmt::format("{}: button '{}' is not left or right", at, b));
                st.event.button =
                    b == "left" ? InputEvent::Button::Left : InputEvent::Button::Right;
                st.event.pos = point(e, "from", at);
                st.to = point(e, "to", at);
                st.frames = e.value("frames", 10);
                if (st.frames < 1)
                    throw FormatError(fmt::format("{}: \"frames\" must be >= 1", at));
            } else if (st.type == "wheel") {
                st.event.kind = InputEvent::Kind::Wheel;
                st.event.wheel = e.value("notches", 1.0);
            } else if (st.type == "key") {
                const std::string k = e.at("key").get<std::string>();
                if (k.size() != 1)
                    throw FormatError(fmt::format("{}: key '{}' is not one character", at, k));
                st.event.kind = InputEvent::Kind::Key;
                st.event.key = k[0];
            } else if (st.type == "wait") {
                st.until = e.value("until", std::string("refined"));
                if (st.until != "refined" && st.until != "idle" && st.until != "remote")
                    throw FormatError(
                        fmt::format("{}: until '{}' is not refined, idle or remote", at, st.until));
                st.count = e.value("count", 1);
                st.timeout = e.value("timeout", 60.0);
            } else if (st.type == "screenshot") {
                st.event.kind = InputEvent::Kind::Screenshot;
                st.event.file = e.at("file").get<std::string>();
                st.event.window = e.value("window", false);
            } else if (st.type == "quit") {
                st.event.kind = InputEvent::Kind::Quit;
            } else {
                throw FormatError(
                    fmt::format("{}: unknown type '{}' (drag, wheel, key, wait, screenshot, quit)",
                                at, st.type));
            }
            s.mSteps.push_back(std::move(st));
        } catch (const nlohmann::json::exception& ex) {
            throw FormatError(fmt::format("{}: {}", at, ex.what()));
        }
    }
    return s;
}

std::vector<InputEvent> InputScript::poll(double nowS, const Status& status) {
    std::vector<InputEvent> out;
    while (mNext < mSteps.size()) {
        Step& st = mSteps[mNext];
        if (mStepStart < 0) mStepStart = nowS;
        if (nowS - mStepStart < st.after) break;
        if (st.type == "drag") {
            if (mDragFrame < 0) {
                InputEvent press = st.event;
                press.kind = InputEvent::Kind::Press;
                out.push_back(press);
                mDragFrame = 0;
            }
            // One move per frame, so that every step of the drag is drawn.
            ++mDragFrame;
            InputEvent move = st.event;
            move.kind = InputEvent::Kind::Move;
            move.pos = st.event.pos + (st.to - st.event.pos) * (double(mDragFrame) / st.frames);
            out.push_back(move);
            if (mDragFrame < st.frames) return out;
            InputEvent release = move;
            release.kind = InputEvent::Kind::Release;
            out.push_back(release);
            mDragFrame = -1;
        } else if (st.type == "wait") {
            if (mWaitStart < 0) mWaitStart = nowS;
            const bool met = st.until == "idle"     ? status.idle
                             : st.until == "remote" ? status.remoteChanges >= uint64_t(st.count)
                                                    : status.refined;
            if (!met) {
                if (nowS - mWaitStart > st.timeout)
                    throw RuntimeError(fmt::format("{}: event {}: still not {} after {} s", mWhere,
                                                   mNext, st.until, st.timeout));
                return out;
            }
            mWaitStart = -1;
        } else {
            out.push_back(st.event);
        }
        ++mNext;
        mStepStart = -1;
        // An event ends the frame: the viewer must apply it (a release, a reset) before a
        // following wait looks at its status.
        if (st.type != "wait") return out;
    }
    return out;
}

}  // namespace voxwall::viewer
