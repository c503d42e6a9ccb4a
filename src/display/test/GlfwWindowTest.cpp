// GlfwWindowTest.cpp — a GLFW window under X: drawing into it, and fullscreen placement.
#include <gtest/gtest.h>

#include <cstdlib>

#include "voxwall/core/Error.h"
#include "voxwall/display/GlfwWindow.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/VolumeRenderer.h"
#include "voxwall/render/gl/VolumeTexture.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/test/XvfbServer.h"

namespace voxwall::display {
namespace {

using namespace voxwall::render;
using namespace voxwall::render::test;

// The viewer's path: the same renderer into a window, on an Xvfb of its own.
TEST(GlfwWindow, RendersIntoAWindow) {
    voxwall::test::XvfbServer x;
    ASSERT_FALSE(x.display().empty()) << "Xvfb did not start (is it installed?)";
    ::setenv("DISPLAY", x.display().c_str(), 1);
    {
        GlfwWindow win(64, 48, "voxwall test", false);
        EXPECT_NE(win.description().find("4.5"), std::string::npos) << win.description();
        const Vec3i dims{16, 16, 16};
        const auto vol = makeVolume(dims, [](auto, auto, auto) { return uint8_t(200); });
        VolumeRenderer renderer({dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}});
        renderer.setTransferFunction(constantTf(0.01f));
        VolumeTexture tex(SampleType::UInt8, 0, {{0, 0, 0}, dims}, dims, vol);
        Framebuffer fb(64, 48);
        fb.clear();
        renderer.render(tex, faceOn(), RenderParams{}, fb);
        const auto img = fb.read();
        EXPECT_GT(img.at(32, 24)[3], 0.9f);
        fb.blitToDefault(64, 48);
        win.swapBuffers();
    }
    context();  // back to the shared headless context for the other tests
    ::unsetenv("DISPLAY");
}

// Fullscreen on a monitor the display does not have: a clear error naming the display.
TEST(GlfwWindow, AMissingMonitorIsAClearError) {
    voxwall::test::XvfbServer x;
    ASSERT_FALSE(x.display().empty()) << "Xvfb did not start (is it installed?)";
    ::setenv("DISPLAY", x.display().c_str(), 1);
    WindowPlacement place;
    place.monitor = 3;
    try {
        GlfwWindow win(64, 48, "voxwall test", place);
        ADD_FAILURE() << "a window on monitor 3 of a one-monitor display";
    } catch (const RuntimeError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("monitor 3"), std::string::npos) << what;
        EXPECT_NE(what.find("DISPLAY=" + x.display()), std::string::npos) << what;
        EXPECT_NE(what.find("1 monitor"), std::string::npos) << what;
    }
    // Monitor 0 exists: fullscreen at its size.
    place.monitor = 0;
    {
        GlfwWindow win(64, 48, "voxwall test", place);
        const auto size = win.framebufferSize();
        EXPECT_EQ(size[0], 1024);
        EXPECT_EQ(size[1], 768);
    }
    context();
    ::unsetenv("DISPLAY");
}

}  // namespace
}  // namespace voxwall::display

// Under LeakSanitizer (CI's ASan run): Mesa and LLVM keep process-lifetime allocations (the
// JIT, driver singletons) that are not ours to free; some are reported from the driver after it
// was unloaded, hence the unknown module.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libEGL_mesa\nleak:swrast_dri\nleak:libLLVM\nleak:libglapi\nleak:libgallium\n"
           "leak:libEGL.so\nleak:libGLX_mesa\nleak:libglfw\nleak:libX11\nleak:<unknown module>\n";
}
