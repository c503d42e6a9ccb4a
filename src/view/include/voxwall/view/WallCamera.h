// voxwall/view/WallCamera.h — the matrices of one view of a wall: the volume transform, the
// camera, the whole-wall projection and each tile's part of it.
//
// Frames are those of ViewParams.h (object [0,1]^3; world metres, origin at the canvas centre,
// y up, the wall in z = 0). Projections are OpenGL's: right-handed eye space looking down -z,
// clip space with x right, y up, NDC z in [-1, 1] (-1 = near). A tile's projection maps its
// active rectangle exactly onto NDC [-1,1]^2, so neighbouring tiles meet exactly and whatever
// lies behind a bezel falls outside every tile (bezel compensation).
//
// Depth range: orthographic near/far enclose the volume's bounding sphere. Perspective: far
// encloses it, near is the sphere's front (or 1/1000 of the eye distance if the sphere reaches
// the eye), so nothing of the volume in front of the eye is clipped by the far plane.
//
// Wall pixels (for clipping, as the paper's gluProject with the whole-wall viewport): origin at
// the canvas's top-left, x right, y DOWN, bezels included (see voxwall/wall/Wall.h).
#pragma once

#include <optional>

#include <glm/glm.hpp>

#include "voxwall/view/ViewParams.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::view {

class WallCamera {
  public:
    /// volumeExtent: the volume's physical size, dims * spacing (any unit: only ratios matter).
    WallCamera(const wall::Wall& wall, const ViewParams& params, glm::dvec3 volumeExtent);

    const glm::dmat4& model() const { return mModel; }  ///< object -> world
    const glm::dmat4& view() const { return mView; }    ///< world -> eye
    double nearPlane() const { return mNear; }
    double farPlane() const { return mFar; }
    bool perspective() const { return mPerspective; }
    /// World position of the eye (perspective) or of the orthographic camera.
    glm::dvec3 eye() const { return mEye; }

    /// Projection (eye -> clip) of a rectangle given in wall metres (y down), e.g. a tile's.
    glm::dmat4 projection(const wall::Rect& wallMetres) const;
    glm::dmat4 wallProjection() const { return projection(mCanvas); }
    /// objectToClip of a tile: projection(tile rect) * view * model.
    glm::dmat4 tileObjectToClip(const wall::Tile& tile) const;

    /// Bounding rectangle in wall pixels of the object-space box [lo, hi] (its 8 corners
    /// projected; in perspective the box is first cut at the near plane, so the part behind
    /// it is ignored). nullopt if no part of the box is in front of the near plane.
    std::optional<wall::Rect> projectBoxToWallPixels(glm::dvec3 lo, glm::dvec3 hi) const;
    /// Smallest eye-space depth (distance along -z) of the box's corners, at least nearPlane().
    double minDepth(glm::dvec3 lo, glm::dvec3 hi) const;
    /// On-screen size, in tile pixels, of a world length lying at eye depth `depth` parallel to
    /// the wall (orthographic: independent of depth). Uses the finer of the two pixel pitches.
    double worldLengthToPixels(double worldLength, double depth) const;
    /// World length of one object-space unit along each object axis (s * extent * scale).
    glm::dvec3 objectAxisLengths() const { return mAxisLengths; }

  private:
    glm::dvec4 eyeToWallPixels(glm::dvec4 eyePoint) const;

    wall::Wall mWall;
    wall::Rect mCanvas;
    bool mPerspective = false;
    glm::dmat4 mModel{1.0}, mView{1.0};
    glm::dvec3 mEye{0.0}, mAxisLengths{1.0};
    double mNear = 0, mFar = 1;
    glm::dmat4 mWallProjection{1.0};
};

}  // namespace voxwall::view
