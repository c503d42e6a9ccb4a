// Trackball.cpp — sphere/hyperbola lifting, axis-angle steps, Rz*Ry*Rx Euler extraction.
#include "voxwall/viewer/Trackball.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace voxwall::viewer {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

glm::dmat3 axisRotation(glm::dvec3 axis, double rad) {
    return glm::dmat3(glm::rotate(glm::dmat4(1.0), rad, axis));
}
}  // namespace

glm::dvec3 Trackball::lift(glm::dvec2 p) {
    const double r2 = glm::dot(p, p);
    // Inside radius 1/sqrt(2) the sphere, outside the hyperbola z = 1/(2r) that meets it there:
    // no jump at the edge, and points far outside still rotate a little.
    const double z = r2 <= 0.5 ? std::sqrt(1.0 - r2) : 0.5 / std::sqrt(r2);
    return glm::normalize(glm::dvec3(p, z));
}

void Trackball::drag(glm::dvec2 from, glm::dvec2 to) {
    const glm::dvec3 a = lift(from), b = lift(to);
    const glm::dvec3 axis = glm::cross(a, b);
    const double len = glm::length(axis);
    if (len < 1e-12) return;
    const double angle = std::atan2(len, glm::dot(a, b));
    mRotation = axisRotation(axis / len, angle) * mRotation;
}

glm::dmat3 Trackball::fromEuler(glm::dvec3 deg) {
    const glm::dvec3 r = deg * kDeg;
    return axisRotation({0, 0, 1}, r.z) * axisRotation({0, 1, 0}, r.y) *
           axisRotation({1, 0, 0}, r.x);
}

glm::dvec3 Trackball::toEuler(const glm::dmat3& m) {
    // glm is column-major: m[col][row]. For R = Rz(c) Ry(b) Rx(a):
    // R(2,0) = -sin b, R(2,1) = cos b sin a, R(2,2) = cos b cos a, R(1,0) = cos b sin c, R(0,0) =
    // cos b cos c.
    const double r20 = std::clamp(m[0][2], -1.0, 1.0);
    const double b = std::asin(-r20);
    double a, c;
    if (std::abs(r20) < 1.0 - 1e-12) {
        a = std::atan2(m[1][2], m[2][2]);
        c = std::atan2(m[0][1], m[0][0]);
    } else {
        // Gimbal lock: only a - c (or a + c) is defined; put it all in c.
        a = 0;
        c = std::atan2(-m[1][0], m[1][1]);
    }
    return glm::dvec3(a, b, c) / kDeg;
}

}  // namespace voxwall::viewer
