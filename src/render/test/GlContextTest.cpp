// GlContextTest.cpp — headless EGL contexts, platform names, and a GLFW window under X.
#include <gtest/gtest.h>

#include <cstdlib>

#include "RenderTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/GlfwWindow.h"
#include "voxwall/test/XvfbServer.h"

namespace voxwall::render::test {
namespace {

TEST(EglContext, MakesAnOpenGL45CoreContext) {
    auto& ctx = context();
    EXPECT_NE(ctx.platform(), GlPlatform::Auto);
    EXPECT_NE(ctx.description().find("4.5"), std::string::npos) << ctx.description();
}

TEST(EglContext, PlatformNames) {
    for (auto p :
         {GlPlatform::Auto, GlPlatform::Device, GlPlatform::Surfaceless, GlPlatform::Pbuffer})
        EXPECT_EQ(parseGlPlatform(glPlatformName(p)), p);
    EXPECT_FALSE(parseGlPlatform("wayland"));
}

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
}  // namespace voxwall::render::test

// Under LeakSanitizer (CI's ASan run): Mesa and LLVM keep process-lifetime allocations (the
// JIT, driver singletons) that are not ours to free; some are reported from the driver after it
// was unloaded, hence the unknown module.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libEGL_mesa\nleak:swrast_dri\nleak:libLLVM\nleak:libglapi\nleak:libgallium\n"
           "leak:libEGL.so\nleak:libGLX_mesa\nleak:libglfw\nleak:libX11\nleak:<unknown module>\n";
}
