// GlContextTest.cpp — headless EGL contexts and platform names.
#include <gtest/gtest.h>

#include "voxwall/core/Error.h"
#include "voxwall/test/RenderTestUtil.h"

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

}  // namespace
}  // namespace voxwall::render::test

// Under LeakSanitizer (CI's ASan run): Mesa and LLVM keep process-lifetime allocations (the
// JIT, driver singletons) that are not ours to free; some are reported from the driver after it
// was unloaded, hence the unknown module.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libEGL_mesa\nleak:swrast_dri\nleak:libLLVM\nleak:libglapi\nleak:libgallium\n"
           "leak:libEGL.so\nleak:libGLX_mesa\nleak:libglfw\nleak:libX11\nleak:<unknown module>\n";
}
