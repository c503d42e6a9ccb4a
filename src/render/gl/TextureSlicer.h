// TextureSlicer.h (private) — the paper's method: view-aligned proxy planes through the 3D
// texture, blended back to front.
//
// Each plane of the shared stack is cut with the drawn box on the CPU (a polygon of 3 to 6
// corners, the classic slicing of Rezk-Salama/Engel) and all planes go to the GPU in one draw.
// MIP renders the largest value with GL_MAX blending into a scratch target, then classifies it.
#pragma once

#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "DrawSetup.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

class TextureSlicer {
  public:
    TextureSlicer();
    void draw(const DrawSetup& s, Framebuffer& target);
    /// Triangles (3 object-space corners each) of the planes cutting the box, back to front.
    static std::vector<glm::vec3> slicePolygons(const DrawSetup& s);
    /// Planes drawn by the last draw().
    int lastPlaneCount() const { return mPlanes; }

  private:
    gl::Program mSlice[3], mResolve;  ///< slice programs per Mode, built on first use
    gl::VertexArray mVao, mEmptyVao;
    gl::Buffer mVbo;
    size_t mVboBytes = 0;
    std::unique_ptr<Framebuffer> mScratch;
    int mPlanes = 0;
};

}  // namespace voxwall::render
