// voxwall/render/GlfwWindow.h — an OpenGL 4.5 core context with a window (GLFW), for the
// viewer. The renderer draws into a Framebuffer as it does headless, then blits it here.
#pragma once

#include <array>
#include <string>

#include "voxwall/render/GlContext.h"

struct GLFWwindow;

namespace voxwall::render {

class GlfwWindow final : public GlContext {
  public:
    /// RuntimeError naming the display and GLFW's error if no window or context can be made.
    GlfwWindow(int width, int height, const std::string& title, bool visible = true);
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

}  // namespace voxwall::render
