// voxwall/viewer/InputScript.h — timed input events from a JSON file (--script), so that a run
// of the viewer can be repeated exactly: in tests, for screenshots, for benchmarks.
//
// Format: {"events": [ ... ]} (or just the array). Each event waits "after" seconds (default 0)
// after the previous one has finished, then:
//   {"type": "drag", "button": "left"|"right", "from": [u, v], "to": [u, v], "frames": N}
//       press at from, N moves (one per frame) to `to`, release; u, v in wall-area fractions
//   {"type": "wheel", "notches": 1}           > 0 zooms in
//   {"type": "key", "key": "m"}               one of the viewer's keys (docs/VIEWER.md)
//   {"type": "wait", "until": "refined"|"idle"|"remote", "timeout": 30}
//       refined: every tile at its budget level; idle: that and prefetch finished; remote: the
//       web remote's changes applied so far reach "count" (default 1)
//   {"type": "screenshot", "file": "wall.png", "window": false}
//       the whole wall (as the level overlay shows it when on); window: the window, HUD included
//   {"type": "quit"}
// FormatError naming the file and the event on anything else.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/viewer/InputEvent.h"

namespace voxwall::viewer {

class InputScript {
  public:
    /// What the viewer reports each frame, for "wait" events.
    struct Status {
        bool refined = false;        ///< refinement finished (all tiles at their budget level)
        bool idle = false;           ///< refined and the loader has nothing left to do
        uint64_t remoteChanges = 0;  ///< changes from the web remote applied so far
    };

    InputScript() = default;
    static InputScript load(const std::filesystem::path& path);
    static InputScript fromJson(const nlohmann::json& j, const std::string& where);

    /// The events due in this frame at time nowS (seconds since the viewer started): at most
    /// one script event per frame (a drag: one move per frame), so that status reflects it
    /// before the next wait is checked; a wait holds everything after it until its condition
    /// holds (RuntimeError after its timeout).
    std::vector<InputEvent> poll(double nowS, const Status& status);
    bool finished() const { return mNext >= mSteps.size(); }
    size_t size() const { return mSteps.size(); }

  private:
    struct Step {
        std::string type;
        double after = 0;
        InputEvent event;  ///< wheel, key, screenshot, quit; button/pos for drag
        glm::dvec2 to{0.5, 0.5};
        int frames = 10;
        std::string until;
        double timeout = 60;
        int count = 1;  ///< wait until remote: this many changes
    };
    std::vector<Step> mSteps;
    std::string mWhere;
    size_t mNext = 0;
    double mStepStart = -1;  ///< when the current step's "after" began (-1: not yet)
    int mDragFrame = -1;     ///< frames of the current drag done (-1: not pressed yet)
    double mWaitStart = -1;
};

}  // namespace voxwall::viewer
