// voxwall/render/TilePicture.h — a tile's picture kept where its backend drew it (a GL texture,
// or the CPU's float pixels), so that only what is needed leaves the GPU: a node's windows draw
// it in-GPU (ImagePresenter, when the windows share the backend's GL objects), and the pixels
// are read back only for what is written to files or sent to the front-end, downscaled there
// first when the front-end wants it smaller.
//
// A picture holds its backend's render target: the backend draws the next tiles into other
// targets while it is held, and reuses it once it is dropped. Pictures must not outlive their
// backend. GL pictures make their backend's context current to read.
#pragma once

#include <array>
#include <cstdint>

#include "voxwall/render/Image.h"

namespace voxwall::render {

class TilePicture {
  public:
    virtual ~TilePicture() = default;
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    /// The premultiplied float pixels (rows top-down), as TileBackend::read() returns them.
    virtual FloatImage read() const = 0;
    /// Composited over `background` and quantised (FloatImage::toImage), box-filtered to w x h
    /// (Image::resized) when that differs from the picture's size; on GL only the w x h result
    /// is read back. Within 1/255 of read().toImage(background).resized(w, h).
    virtual Image image(std::array<float, 3> background, int w, int h) const = 0;
    Image image(std::array<float, 3> background = {0, 0, 0}) const {
        return image(background, mWidth, mHeight);
    }

  protected:
    TilePicture(int width, int height) : mWidth(width), mHeight(height) {}

  private:
    int mWidth, mHeight;
};

/// A picture in CPU memory: its 8-bit image, made once per background and kept, so that a
/// window uploads it without another copy.
class CpuTilePicture : public TilePicture {
  public:
    virtual const Image& composited(std::array<float, 3> background) const = 0;

  protected:
    using TilePicture::TilePicture;
};

/// Pixels this process has read back from GL render targets to the CPU (TileBackend::read,
/// Framebuffer::read, GL TilePicture reads): for tests and stats.
struct Readbacks {
    uint64_t count = 0;
    uint64_t bytes = 0;
};
Readbacks readbacks();
/// Counts a readback for readbacks(): what a GL backend calls for each one.
void countReadback(uint64_t bytes);

}  // namespace voxwall::render
