// voxwall/viewer/Interaction.h — what the user does to the view, shared by both viewers (the
// single-machine Viewer and the cluster's front-end alike): mouse and script events move the view
// (left-drag: trackball, right-drag: pan, wheel: zoom), keys switch the transfer function,
// method and mode, toggle the level overlay and the HUD, take screenshots, reset, quit; on a
// multichannel store keys 1-9 toggle channels 1-9 (0-based channel key-1, which becomes the
// active one), C makes the next channel active, V toggles the active channel (any of 16), B
// switches the blend between additive and max.
//
// Moving starts an interaction; it ends when the button is released after a drag, or after
// settleMs without a change (a wheel has no release), which is when a viewer refines.
#pragma once

#include <deque>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/display/GlfwWindow.h"
#include "voxwall/node/FrameState.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/viewer/InputEvent.h"
#include "voxwall/viewer/Trackball.h"

namespace voxwall::viewer {

class Interaction {
  public:
    /// What one event changed.
    struct Changes {
        bool began = false;     ///< an interaction started (the view was still before)
        bool view = false;      ///< the view moved
        bool tf = false;        ///< transfer function (key T)
        bool params = false;    ///< method or mode (keys M, O)
        bool channels = false;  ///< channels shown, active channel or blend (1-9, C, V, B)
        bool display = false;   ///< level overlay or HUD (keys L, H): compose again
        bool key = false;       ///< a viewer key was handled
    };

    /// tf: the starting preset name or file (a file goes first in the T cycle).
    Interaction(view::ViewParams view, render::RenderParams params, const std::string& tf,
                double settleMs, bool hud, bool levelOverlay);

    /// Sends the window's mouse, wheel and key events to pending(); wallFraction: the part of
    /// the window's height that shows the wall (the rest is the help strip).
    void attach(display::GlfwWindow& window, double wallFraction);
    /// Events from the window since the last call.
    std::vector<InputEvent> takePending();

    /// Applies one event at time nowMs; aspect: the wall area's width / height; frame: for the
    /// name of a key-S screenshot.
    Changes apply(const InputEvent& e, double nowMs, double aspect, int frame);
    /// Interacting, no button held, and settleMs since the last change: time to refine.
    bool settled(double nowMs) const {
        return interacting && !dragging && nowMs - lastChangeMs >= settleMs;
    }
    /// The view set from elsewhere (the web remote's POST): like key R to that view, a finished
    /// interaction.
    Changes jumpTo(const view::ViewParams& v, double nowMs);
    /// The refinement of the current view has begun.
    void refining() { interacting = false; }
    /// A finished interaction, as at start-up: refine at once.
    void startSettled() {
        interacting = true;
        lastChangeMs = -settleMs;
    }

    const std::string& tfName() const { return tfNames[tfIndex]; }
    /// The fields a "key" log line records.
    nlohmann::json keyState(char key) const;

    view::ViewParams view, initialView;
    render::RenderParams params;
    /// A multichannel store's channel count (0: the channel keys do nothing) and what is shown.
    int channelCount = 0;
    node::ChannelView channels;
    std::vector<std::string> tfNames;
    size_t tfIndex = 0;
    double settleMs;
    bool hud, levelOverlay;
    bool dragging = false, interacting = false, quit = false;
    double lastChangeMs = 0;
    /// Screenshots asked for (file, whole window with HUD), taken and cleared by the viewer.
    std::vector<std::pair<std::filesystem::path, bool>> screenshots;

  private:
    void moved(double nowMs, Changes& c);
    void onKey(char key, double nowMs, int frame, Changes& c);

    Trackball mTrackball;
    bool mMovedInDrag = false;
    InputEvent::Button mDragButton = InputEvent::Button::Left;
    glm::dvec2 mLastPos{0.5};
    std::deque<InputEvent> mPending;
    double mWallFraction = 1;
};

}  // namespace voxwall::viewer
