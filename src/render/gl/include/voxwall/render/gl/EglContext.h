// voxwall/render/gl/EglContext.h — a headless OpenGL 4.5 core context through EGL.
//
// Rendering goes to framebuffer objects, so no window system is needed: on a CPU-only machine
// Mesa's llvmpipe through the surfaceless platform, on a GPU machine the vendor driver through
// the EGL device platform. Failure is a RuntimeError that names each platform tried and its EGL
// error, never a crash.
#pragma once

#include <memory>

#include "voxwall/render/GlContext.h"

namespace voxwall::render {

class EglContext final : public GlContext {
  public:
    /// platform Auto also honours $VOXWALL_GL_PLATFORM (device|surfaceless|pbuffer).
    explicit EglContext(GlPlatform platform = GlPlatform::Auto);
    ~EglContext() override;
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    void makeCurrent() override;
    std::string description() const override;
    /// The platform that worked (never Auto).
    GlPlatform platform() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::render
