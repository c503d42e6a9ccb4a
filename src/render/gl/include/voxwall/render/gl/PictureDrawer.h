// voxwall/render/gl/PictureDrawer.h — draws a tile's float picture (a premultiplied RGBA32F
// texture, GL rows bottom-up) over a background into the bound draw framebuffer: what a node's
// window shows of a GL picture without reading it back, and the downscaled readback of a GL
// picture. The same arithmetic as FloatImage::toImage then Image::resized (composite, quantise to 8
// bits, area-average), so the GPU's result is within 1/255 of the CPU's.
#pragma once

#include <array>
#include <cstdint>

#include "voxwall/render/TilePicture.h"
#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

class PictureDrawer {
  public:
    /// Its program and vertex array belong to the context current now (vertex arrays are not
    /// shared between contexts).
    PictureDrawer();
    /// Draws the texW x texH picture `texture` over the whole w x h draw framebuffer that is
    /// bound. topDown: the target's row 0 is the picture's top row (a readback into an Image);
    /// else it stands upright (a window).
    void draw(GLuint texture, int texW, int texH, std::array<float, 3> background, int w, int h,
              bool topDown) const;

  private:
    gl::Program mProgram;
    gl::VertexArray mVao;
};

/// A picture in a GL texture: what ImagePresenter draws in-GPU when the current context shares
/// its backend's objects.
class GlTilePicture : public TilePicture {
  public:
    virtual GLuint texture() const = 0;
    /// The backend's context is a sharing GlfwWindow (WindowPlacement::share).
    virtual bool sharedWithWindows() const = 0;

  protected:
    using TilePicture::TilePicture;
};

}  // namespace voxwall::render
