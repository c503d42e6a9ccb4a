// RayCaster.h (private) — single-pass GPU ray casting: one fragment per pixel marches its ray
// front to back over the shared plane stack, with early ray termination and empty-space
// skipping (cells the transfer function makes invisible are jumped over in one step).
#pragma once

#include "DrawSetup.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

class RayCaster {
  public:
    RayCaster();
    void draw(const DrawSetup& s, Framebuffer& target);
    /// A colour or multi-channel volume (kRaycastColourFragment), leaping as `s` says.
    void drawColour(const DrawSetup& s, const ColourSetup& c, Framebuffer& target);

  private:
    gl::Program mPrograms[3];           ///< per Mode, built on first use
    gl::Program mColourPrograms[3][3];  ///< per interpretation (rgb, rgba, multi) and Mode
    gl::VertexArray mVao;
};

}  // namespace voxwall::render
