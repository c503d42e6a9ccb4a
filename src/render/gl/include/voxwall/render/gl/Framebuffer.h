// voxwall/render/gl/Framebuffer.h — an offscreen RGBA32F render target.
//
// Float, so that hundreds of blended slices do not pile up 8-bit rounding and so that tests can
// compare opacities to an analytic value. Holds premultiplied colour with alpha = opacity,
// cleared to transparent; the background is composited when converting to an Image.
#pragma once

#include <cstdint>
#include <memory>

#include "voxwall/render/Image.h"

namespace voxwall::render {

class Framebuffer {
  public:
    /// RuntimeError if the driver cannot make a complete framebuffer of that size.
    Framebuffer(int width, int height);
    ~Framebuffer();
    Framebuffer(Framebuffer&&) noexcept;
    Framebuffer& operator=(Framebuffer&&) noexcept;

    int width() const;
    int height() const;
    /// Binds as the draw target and sets the viewport to the whole target.
    void bind() const;
    /// Clears to transparent black.
    void clear() const;
    uint32_t colorTexture() const;
    /// Reads the pixels back, rows top to bottom (waits for rendering to finish).
    FloatImage read() const;
    /// Copies to the default framebuffer (a window) of size w x h.
    void blitToDefault(int w, int h) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::render
