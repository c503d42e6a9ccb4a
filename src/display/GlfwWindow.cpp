// GlfwWindow.cpp — GLFW window with a 4.5 core context; errors become RuntimeError.
#include "voxwall/display/GlfwWindow.h"

#include <epoxy/gl.h>  // before GLFW, which would include GL/gl.h itself

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <vector>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/render/gl/PictureDrawer.h"

namespace voxwall::display {

using namespace voxwall::render;

namespace {

std::mutex gGlfwMutex;
int gWindows = 0;
std::string gLastError;
// The live sharing windows: one share group, as each new one shares with the first.
std::vector<GLFWwindow*> gSharing;

void onGlfwError(int code, const char* text) {
    gLastError = fmt::format("{} (0x{:x})", text, code);
}

std::string displayName() {
    const char* d = std::getenv("DISPLAY");
    return d && *d ? fmt::format("DISPLAY={}", d) : std::string("DISPLAY unset");
}

}  // namespace

GlfwWindow::GlfwWindow(int width, int height, const std::string& title, bool visible)
    : GlfwWindow(width, height, title, WindowPlacement{-1, std::nullopt, visible, true}) {}

GlfwWindow::GlfwWindow(int width, int height, const std::string& title,
                       const WindowPlacement& placement) {
    std::lock_guard lock(gGlfwMutex);
    const bool visible = placement.visible;
    glfwSetErrorCallback(onGlfwError);
    gLastError.clear();
    if (gWindows == 0 && !glfwInit())
        throw RuntimeError(
            fmt::format("cannot initialise GLFW ({}): {}", displayName(), gLastError));
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    // EGL, not GLX: a process may also hold headless EglContexts, and GLX refuses (BadAccess,
    // fatal under Xlib) to make a context current on a thread where an EGL one is current.
    glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
    glfwWindowHint(GLFW_DECORATED, placement.decorated ? GLFW_TRUE : GLFW_FALSE);
    GLFWmonitor* monitor = nullptr;
    if (placement.monitor >= 0) {
        int count = 0;
        GLFWmonitor** monitors = glfwGetMonitors(&count);
        if (placement.monitor >= count) {
            if (gWindows == 0) glfwTerminate();
            throw RuntimeError(fmt::format(
                "cannot open a fullscreen window on monitor {}: {} has {} monitor{} (use "
                "`windowed`, or fix the wall file's display numbers)",
                placement.monitor, displayName(), count, count == 1 ? "" : "s"));
        }
        monitor = monitors[placement.monitor];
        if (const GLFWvidmode* mode = glfwGetVideoMode(monitor)) {
            width = mode->width;
            height = mode->height;
        }
    } else if (placement.position) {
        glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);  // shown once it is in place (GLFW 3.3)
    }
    GLFWwindow* share = placement.share && !gSharing.empty() ? gSharing.front() : nullptr;
    mWindow = glfwCreateWindow(width, height, title.c_str(), monitor, share);
    if (mWindow && !monitor && placement.position) {
        glfwSetWindowPos(mWindow, (*placement.position)[0], (*placement.position)[1]);
        if (visible) glfwShowWindow(mWindow);
    }
    if (!mWindow) {
        if (gWindows == 0) glfwTerminate();
        throw RuntimeError(fmt::format("cannot create a {}x{} window with OpenGL 4.5 core ({}): {}",
                                       width, height, displayName(), gLastError));
    }
    ++gWindows;
    if (placement.share) gSharing.push_back(mWindow);
    glfwMakeContextCurrent(mWindow);
    glfwSwapInterval(0);
}

GlfwWindow::~GlfwWindow() {
    std::lock_guard lock(gGlfwMutex);
    std::erase(gSharing, mWindow);
    glfwDestroyWindow(mWindow);
    if (--gWindows == 0) glfwTerminate();
}

bool currentContextIsSharingWindow() {
    std::lock_guard lock(gGlfwMutex);
    GLFWwindow* current = gSharing.empty() ? nullptr : glfwGetCurrentContext();
    return current && std::find(gSharing.begin(), gSharing.end(), current) != gSharing.end();
}

void GlfwWindow::makeCurrent() {
    glfwMakeContextCurrent(mWindow);
}

std::string GlfwWindow::description() const {
    return fmt::format("GLFW window ({}): {}, {}", displayName(), currentGlRenderer(),
                       currentGlVersion());
}

std::array<int, 2> GlfwWindow::framebufferSize() const {
    std::array<int, 2> s{0, 0};
    glfwGetFramebufferSize(mWindow, &s[0], &s[1]);
    return s;
}

bool GlfwWindow::shouldClose() const {
    return glfwWindowShouldClose(mWindow);
}
void GlfwWindow::swapBuffers() {
    glfwSwapBuffers(mWindow);
}
void GlfwWindow::pollEvents() {
    glfwPollEvents();
}

}  // namespace voxwall::display
