// voxwall/remote/Change.h — what one request of the web remote asks of the viewer: a partial view
// (the --view file's keys, checked by view::ViewParams::fromJson, the code that reads --view
// files), transfer function, window, opacity, method, mode, a reset, and pointer events that
// the viewer feeds to its Interaction exactly as the control window's mouse.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/render/RenderParams.h"

namespace voxwall::remote {

/// A mouse or touch event of the page, in wall-area fractions (0,0 top left), as the control
/// window's: a right-button drag pans (shift-drag, two fingers), a left one rotates.
struct PointerEvent {
    enum class Kind { Press, Release, Move, Wheel };
    Kind kind = Kind::Move;
    bool right = false;
    double x = 0.5, y = 0.5;
    double notches = 0;  ///< Wheel: > 0 zooms in (fractional for a pinch)
};

struct Change {
    uint64_t id = 0;  ///< set by the server: GET /api/state's "applied" reaches it when applied
    std::chrono::steady_clock::time_point received;  ///< set by the server
    nlohmann::json view = nlohmann::json::object();  ///< view-file keys to replace
    std::optional<std::string> tf;                   ///< a preset name
    std::optional<std::array<double, 2>> window;     ///< the TF window in stored values
    bool clearWindow = false;                        ///< "window": null: the data range again
    std::optional<double> opacity;                   ///< scales the TF's alpha, (0, 100]
    std::optional<render::Method> method;
    std::optional<render::Mode> mode;
    bool reset = false;  ///< the command line's view, as key R
    std::vector<PointerEvent> input;
};

/// What a change may name: the transfer functions the viewer cycles through (presets, and the
/// --tf file's name if one was given) and the store's channel count (0: not multichannel).
struct ChangeRules {
    std::vector<std::string> tfNames;
    int channelCount = 0;
};

/// Limits of one change.
constexpr size_t kMaxInputEvents = 256;

/// The change a JSON object asks for; FormatError with one line ("request: unknown key 'x'")
/// otherwise.
Change parseChange(const nlohmann::json& j, const ChangeRules& rules);

}  // namespace voxwall::remote
