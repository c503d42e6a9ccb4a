// voxwall/viewer/InputEvent.h — one input event, from the window (GLFW) or from a script.
//
// Positions are in wall-area coordinates: (0, 0) the top-left and (1, 1) the bottom-right of the
// part of the window that shows the wall, whatever its pixel size.
#pragma once

#include <string>

#include <glm/glm.hpp>

namespace voxwall::viewer {

struct InputEvent {
    enum class Kind { Press, Release, Move, Wheel, Key, Screenshot, Quit };
    enum class Button { Left, Right };
    Kind kind = Kind::Move;
    Button button = Button::Left;
    glm::dvec2 pos{0.5, 0.5};
    double wheel = 0;     ///< notches, > 0 zooms in
    char key = 0;         ///< lower-case letter or digit (Key)
    std::string file;     ///< Screenshot
    bool window = false;  ///< Screenshot: the whole window (HUD, help line), not just the wall
};

}  // namespace voxwall::viewer
