// Trackball: Euler round trips in the view's convention, drag directions, composition.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "voxwall/viewer/Trackball.h"

using voxwall::viewer::Trackball;

namespace {
void expectNear(const glm::dmat3& a, const glm::dmat3& b, double tol = 1e-9) {
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            EXPECT_NEAR(a[c][r], b[c][r], tol) << "col " << c << " row " << r;
}
}  // namespace

TEST(Trackball, EulerIsRzRyRx) {
    // ViewParams: rotate about world x first, then y, then z.
    const glm::dvec3 deg{30, -20, 75};
    const double k = 3.14159265358979323846 / 180;
    const glm::dmat3 expected = glm::dmat3(glm::rotate(glm::dmat4(1), deg.z * k, {0, 0, 1}) *
                                           glm::rotate(glm::dmat4(1), deg.y * k, {0, 1, 0}) *
                                           glm::rotate(glm::dmat4(1), deg.x * k, {1, 0, 0}));
    expectNear(Trackball::fromEuler(deg), expected);
}

TEST(Trackball, EulerRoundTrip) {
    for (const glm::dvec3 deg :
         {glm::dvec3{0, 0, 0}, glm::dvec3{10, 20, 30}, glm::dvec3{-170, 80, 5},
          glm::dvec3{45, -89, -120}, glm::dvec3{0, 90, 0}, glm::dvec3{20, -90, 40}}) {
        const glm::dmat3 r = Trackball::fromEuler(deg);
        expectNear(Trackball::fromEuler(Trackball::toEuler(r)), r, 1e-7);
    }
}

TEST(Trackball, DragRightTurnsTheFrontRight) {
    Trackball t;
    t.drag({0, 0}, {0.2, 0});
    // The point facing the viewer (+z) moves towards +x, about the world y axis.
    const glm::dvec3 front = t.rotation() * glm::dvec3(0, 0, 1);
    EXPECT_GT(front.x, 0.1);
    EXPECT_NEAR(front.y, 0, 1e-12);
    const glm::dvec3 e = t.eulerDeg();
    EXPECT_NEAR(e.x, 0, 1e-9);
    EXPECT_GT(e.y, 5);
    EXPECT_NEAR(e.z, 0, 1e-9);
}

TEST(Trackball, DragUpTurnsTheFrontUp) {
    Trackball t;
    t.drag({0, 0}, {0, 0.2});
    const glm::dvec3 front = t.rotation() * glm::dvec3(0, 0, 1);
    EXPECT_GT(front.y, 0.1);
    EXPECT_LT(t.eulerDeg().x, -5);  // about +x, negative: +z goes up
}

TEST(Trackball, DragBackUndoes) {
    Trackball t({10, 20, 30});
    const glm::dmat3 r0 = t.rotation();
    t.drag({0.1, 0.3}, {0.5, -0.2});
    t.drag({0.5, -0.2}, {0.1, 0.3});
    expectNear(t.rotation(), r0, 1e-9);
}

TEST(Trackball, StaysARotationOverLongDrags) {
    Trackball t;
    for (int i = 0; i < 2000; ++i) t.drag({0.01 * (i % 7), 0.02}, {0.01 * (i % 7) + 0.013, -0.01});
    const glm::dmat3 r = t.rotation();
    expectNear(glm::transpose(r) * r, glm::dmat3(1.0), 1e-6);
    expectNear(Trackball::fromEuler(t.eulerDeg()), r, 1e-6);
}

TEST(Trackball, LiftIsContinuousAtTheSphereEdge) {
    const double r = std::sqrt(0.5);
    const glm::dvec3 in = Trackball::lift({r - 1e-9, 0}), out = Trackball::lift({r + 1e-9, 0});
    EXPECT_NEAR(glm::length(in - out), 0, 1e-6);
}
