// voxwall/render/ImagePresenter.h — shows a CPU Image in the current window (the viewer's
// composed wall, HUD included) and reads the window back. Added for the viewer: the wall is
// composed on the CPU from tile renders (WallMosaic), so presenting is one texture upload and
// one blit, and the rest of the viewer needs no GL of its own.
#pragma once

#include <memory>

#include "voxwall/render/Image.h"

namespace voxwall::render {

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

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::render
