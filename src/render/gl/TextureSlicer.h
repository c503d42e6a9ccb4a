// TextureSlicer.h (private) — the paper's method: view-aligned proxy planes through the 3D
// texture, blended back to front.
//
// Each plane of the shared stack is cut with the drawn box on the CPU (a polygon of 3 to 6
// corners, the classic slicing of Rezk-Salama/Engel) and all planes go to the GPU in one draw.
// MIP renders the largest value with GL_MAX blending into a scratch picture, then classifies it.
// Colour and multi-channel volumes (drawColour): rgb / rgba composite and iso blend like grey;
// rgb / rgba MIP keep the brightest sample with a depth test on 1 - luminance; multichannel draws
// one scratch picture per visible channel (up to 8 draw buffers a pass) and a full-screen pass
// combines them as the ray caster does.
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
    /// A colour or multi-channel volume (Shaders.h kSliceColourFragment).
    void drawColour(const DrawSetup& s, const ColourSetup& c, Framebuffer& target);
    /// Triangles (3 object-space corners each) of the planes cutting the box, back to front.
    static std::vector<glm::vec3> slicePolygons(const DrawSetup& s);
    /// Planes drawn by the last draw().
    int lastPlaneCount() const { return mPlanes; }

  private:
    /// Uploads the plane polygons of s (mPlanes); false where no plane meets the box.
    bool uploadPlanes(const DrawSetup& s);
    void drawPlanes() const;
    /// Scratch pictures of the target's size with at least `layers` layers, cleared (colour to
    /// 0, depth to 1), the scratch framebuffer bound.
    void clearPictures(const Framebuffer& target, int layers);
    /// Draws into layers first .. first + n - 1 (draw buffers 0 .. n - 1).
    void attachLayers(int first, int n) const;
    /// Draws `program` (a full-screen pass reading the pictures) over the target.
    void resolve(GLuint program, Framebuffer& target) const;

    gl::Program mSlice[3], mResolve;  ///< slice programs per Mode, built on first use
    gl::Program mColourSlice[3][3], mColourResolve[3][3];  ///< per interpretation and Mode
    gl::VertexArray mVao, mEmptyVao;
    gl::Buffer mVbo;
    size_t mVboBytes = 0;
    size_t mVertices = 0;
    gl::Texture mPictures, mDepth;  ///< GL_TEXTURE_2D_ARRAY RGBA32F; DEPTH_COMPONENT32F
    gl::Framebuffer mScratch;
    int mPictureWidth = 0, mPictureHeight = 0, mPictureLayers = 0;
    int mMaxBuffers = 1;  ///< draw buffers a pass writes (at most 8: kSliceColourFragment's)
    int mPlanes = 0;
};

}  // namespace voxwall::render
