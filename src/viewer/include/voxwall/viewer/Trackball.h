// voxwall/viewer/Trackball.h — left-drag rotation of the volume (a virtual trackball).
//
// Convention: the rotation is the view's R (ViewParams.h: R = Rz * Ry * Rx, world frame x right,
// y up, z towards the viewer). A drag from a to b (window points mapped to [-aspect, aspect] x
// [-1, 1], y up) rotates about the world axis a x b by the angle between the two points lifted
// onto a unit sphere (Bell's hyperbolic sheet outside it), applied after the current rotation,
// so the volume's surface follows the mouse. The matrix is kept and Euler angles are derived
// from it, so long drags do not accumulate Euler round-off.
#pragma once

#include <glm/glm.hpp>

namespace voxwall::viewer {

class Trackball {
  public:
    explicit Trackball(glm::dvec3 eulerDeg = glm::dvec3(0.0)) { reset(eulerDeg); }

    void reset(glm::dvec3 eulerDeg) { mRotation = fromEuler(eulerDeg); }
    /// from, to: points in [-aspect, aspect] x [-1, 1] (y up).
    void drag(glm::dvec2 from, glm::dvec2 to);
    const glm::dmat3& rotation() const { return mRotation; }
    /// Degrees about x, then y, then z (ViewParams::rotateDeg).
    glm::dvec3 eulerDeg() const { return toEuler(mRotation); }

    static glm::dmat3 fromEuler(glm::dvec3 deg);
    /// Inverse of fromEuler (y in [-90, 90]; at +-90 the x angle is 0).
    static glm::dvec3 toEuler(const glm::dmat3& r);
    /// A window point lifted onto the trackball (unit length).
    static glm::dvec3 lift(glm::dvec2 p);

  private:
    glm::dmat3 mRotation{1.0};
};

}  // namespace voxwall::viewer
