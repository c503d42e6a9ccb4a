// voxwall/display/GlfwWindow.h — an OpenGL 4.5 core context with a window (GLFW), for the
// viewer and a node's tile windows. The renderer draws into a Framebuffer as it does headless,
// then draws it here (a tile picture in-GPU when the contexts share objects, see TilePicture).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "voxwall/render/GlContext.h"

struct GLFWwindow;

namespace voxwall::display {

using render::GlContext;

/// Where a window goes: a window of its own (optionally at a screen position), or fullscreen on
/// one of the display's monitors.
struct WindowPlacement {
    int monitor = -1;  ///< fullscreen on monitor `monitor` (0, 1, ... in GLFW's order); -1: none
    std::optional<std::array<int, 2>> position;  ///< top-left in screen pixels (windows only)
    bool visible = true;
    bool decorated = true;
    /// Shares textures and buffers with the process's other sharing windows: a node's GL
    /// backend (a hidden one) and its tile windows, which draw the backend's pictures in-GPU.
    bool share = false;
};

class GlfwWindow final : public GlContext {
  public:
    /// RuntimeError naming the display and GLFW's error if no window or context can be made.
    GlfwWindow(int width, int height, const std::string& title, bool visible = true);
    /// Fullscreen takes the monitor's current video mode (width and height are ignored);
    /// RuntimeError naming the display when it has no such monitor.
    GlfwWindow(int width, int height, const std::string& title, const WindowPlacement& placement);
    ~GlfwWindow() override;
    GlfwWindow(const GlfwWindow&) = delete;
    GlfwWindow& operator=(const GlfwWindow&) = delete;

    void makeCurrent() override;
    std::string description() const override;

    std::array<int, 2> framebufferSize() const;
    bool shouldClose() const;
    void swapBuffers();
    void pollEvents();
    GLFWwindow* handle() const { return mWindow; }

  private:
    GLFWwindow* mWindow = nullptr;
};

/// Whether the current context is a GlfwWindow that shares objects (WindowPlacement::share).
bool currentContextIsSharingWindow();

}  // namespace voxwall::display
