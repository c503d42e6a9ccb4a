// voxwall/render/GlContext.h — an OpenGL 4.5 core context, headless (EglContext) or in a
// window (GlfwWindow). The renderer only needs one to be current; it never asks which kind.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace voxwall::render {

/// How a headless context is made. Auto tries Device (a GPU through EGL_EXT_platform_device),
/// then Surfaceless (EGL_MESA_platform_surfaceless, llvmpipe here), then Pbuffer (the default
/// display with a 1x1 pbuffer).
enum class GlPlatform { Auto, Device, Surfaceless, Pbuffer };

std::optional<GlPlatform> parseGlPlatform(std::string_view name);
std::string_view glPlatformName(GlPlatform p);

class GlContext {
  public:
    virtual ~GlContext() = default;
    /// Makes this context current on the calling thread.
    virtual void makeCurrent() = 0;
    /// e.g. "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6".
    virtual std::string description() const = 0;
};

/// GL_RENDERER / GL_VERSION of the current context, for descriptions and stats.
std::string currentGlRenderer();
std::string currentGlVersion();

}  // namespace voxwall::render
