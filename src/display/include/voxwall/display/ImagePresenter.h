// voxwall/display/ImagePresenter.h — shows a CPU Image in the current window (the viewer's
// composed wall, HUD included), or a tile's picture (a node's tile windows). An Image is one
// texture upload and one blit, so the viewer needs no GL of its own. A GL picture whose backend
// shares objects with this window (WindowPlacement::share) is drawn from its texture in-GPU: no
// readback, no upload.
#pragma once

#include <memory>

#include <array>

#include "voxwall/render/Image.h"
#include "voxwall/render/TilePicture.h"

namespace voxwall::display {

using render::Image;
using render::TilePicture;

class ImagePresenter {
  public:
    /// Needs a current GL context (a GlfwWindow) for its whole life.
    ImagePresenter();
    ~ImagePresenter();
    ImagePresenter(const ImagePresenter&) = delete;
    ImagePresenter& operator=(const ImagePresenter&) = delete;

    /// Draws `image` (row 0 at the top) over the whole default framebuffer of size w x h,
    /// scaled if the sizes differ. Call the window's swapBuffers() afterwards.
    void present(const Image& image, int w, int h);
    /// Draws `picture` over `background` in the same way: from its texture when this context
    /// shares it (area-averaged to w x h as Image::resized does), else its image uploaded once
    /// (a CPU picture's pixels, or a GL one's read back).
    void present(const TilePicture& picture, std::array<float, 3> background, int w, int h);

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::display
