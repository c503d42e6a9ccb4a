// WallCamera: tile projections, bezel compensation, perspective sub-frusta.
#include "voxwall/view/WallCamera.h"

#include <gtest/gtest.h>

#include "TestManifest.h"
#include "voxwall/view/WallPlan.h"

using namespace voxwall;
using namespace voxwall::view;
using voxwall::test::makeWall;

namespace {

glm::dvec3 ndc(const glm::dmat4& m, glm::dvec3 p) {
    const glm::dvec4 c = m * glm::dvec4(p, 1);
    return glm::dvec3(c) / c.w;
}

glm::dvec3 unproject(const glm::dmat4& m, glm::dvec3 n) {
    const glm::dvec4 p = glm::inverse(m) * glm::dvec4(n, 1);
    return glm::dvec3(p) / p.w;
}

}  // namespace

TEST(WallCamera, ZoomOneCentresTheVolumeAndFitsItsLongestEdgeToTheCanvasHeight) {
    const auto wall = makeWall(4, 2);  // 4 m x 2 m
    const WallCamera cam(wall, {}, {2, 1, 1});
    const auto r = *cam.projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(r.width, 200, 1e-9);  // the longest edge = the canvas height (2 m = 200 px)
    EXPECT_NEAR(r.height, 100, 1e-9);
    EXPECT_NEAR(r.x + r.width / 2, 200, 1e-9);
    EXPECT_NEAR(r.y + r.height / 2, 100, 1e-9);
    // The volume's centre is at the middle of the wall: the corner shared by tiles (1,0), (2,1).
    const glm::dvec3 c = ndc(cam.tileObjectToClip(wall.tile(1, 0)), glm::dvec3(0.5));
    EXPECT_NEAR(c.x, 1, 1e-12);
    EXPECT_NEAR(c.y, -1, 1e-12);
    EXPECT_GT(c.z, -1);
    EXPECT_LT(c.z, 1);
}

TEST(WallCamera, BezelCompensationMovesContentByTheBezelWidth) {
    // 2x1 tiles of 1 m, 100 px; 5 cm bezels: a 10 cm (10 px) mullion between the tiles.
    const auto plain = makeWall(2, 1, 1.0, 100, 0.0);
    const auto bezels = makeWall(2, 1, 1.0, 100, 0.05);
    for (const auto* w : {&plain, &bezels}) {
        const WallCamera cam(*w, {}, {1, 1, 1});
        const glm::dmat4 a = cam.tileObjectToClip(w->tile(0, 0)),
                         b = cam.tileObjectToClip(w->tile(1, 0));
        // The content at the right edge of the left tile appears mullion pixels left of the
        // right tile's first pixel: NDC -1 - 2 * 10 / 100.
        const glm::dvec3 p = unproject(a, {1, 0.3, 0.1});
        const double mullionPx = (w->bezel.left + w->bezel.right) / w->pitchX();
        EXPECT_NEAR(ndc(b, p).x, -1 - 2 * mullionPx / 100, 1e-12);
        EXPECT_NEAR(ndc(b, p).y, 0.3, 1e-12);
    }
    // A volume entirely behind the mullion is shown by no tile.
    ViewParams tiny;
    tiny.zoom = 0.05;  // 5 cm cube at the canvas centre, inside the 10 cm mullion
    const auto m = voxwall::test::makeManifest({32, 32, 32}, 1, 1);
    EXPECT_EQ(planWall(m, bezels, tiny, {}).tilesWithData, 0);
    EXPECT_EQ(planWall(m, plain, tiny, {}).tilesWithData, 2);
}

TEST(WallCamera, NeighbouringTilesShareTheirEdges) {
    const auto wall = makeWall(3, 2);
    for (const bool persp : {false, true}) {
        ViewParams v;
        v.rotateDeg = {15, 25, 5};
        if (persp) {
            v.projection = Projection::Perspective;
            v.eye = glm::dvec3(0.4, -0.3, 2.5);
        }
        const WallCamera cam(wall, v, {1, 2, 1.5});
        for (double y : {-0.9, 0.0, 0.7})
            for (double z : {-0.5, 0.2, 0.9}) {
                // Horizontal neighbours: x = +1 of the left tile is x = -1 of the right one.
                const glm::dmat4 a = cam.tileObjectToClip(wall.tile(0, 0)),
                                 b = cam.tileObjectToClip(wall.tile(1, 0));
                const glm::dvec3 q = ndc(b, unproject(a, {1, y, z}));
                EXPECT_NEAR(q.x, -1, 1e-9);
                EXPECT_NEAR(q.y, y, 1e-9);
                EXPECT_NEAR(q.z, z, 1e-9);
                // Vertical neighbours: the bottom edge of row 0 is the top edge of row 1.
                const glm::dmat4 c = cam.tileObjectToClip(wall.tile(2, 0)),
                                 d = cam.tileObjectToClip(wall.tile(2, 1));
                const glm::dvec3 r = ndc(d, unproject(c, {y, -1, z}));
                EXPECT_NEAR(r.x, y, 1e-9);
                EXPECT_NEAR(r.y, 1, 1e-9);
                EXPECT_NEAR(r.z, z, 1e-9);
            }
    }
}

TEST(WallCamera, PerspectiveSubFrustaMeetAtTheEye) {
    // Every tile's frustum has its apex at the eye: the rays through the four tile corners at
    // NDC z = -1 and z = +1 all pass through the same point.
    const auto wall = makeWall(2, 2);
    ViewParams v;
    v.projection = Projection::Perspective;
    v.eye = glm::dvec3(-0.5, 0.25, 3);
    const WallCamera cam(wall, v, {1, 1, 1});
    const glm::dmat4 toWorld = cam.model();
    for (const auto& t : wall.tiles) {
        const glm::dmat4 m = cam.tileObjectToClip(t);
        for (glm::dvec2 xy : {glm::dvec2(-1, -1), glm::dvec2(1, 1), glm::dvec2(-1, 1)}) {
            const glm::dvec3 nearP = glm::dvec3(toWorld * glm::dvec4(unproject(m, {xy, -1}), 1));
            const glm::dvec3 farP = glm::dvec3(toWorld * glm::dvec4(unproject(m, {xy, 1}), 1));
            // The eye lies on the line through nearP and farP.
            const glm::dvec3 dir = glm::normalize(farP - nearP);
            const glm::dvec3 toEye = *v.eye - nearP;
            EXPECT_NEAR(glm::length(glm::cross(dir, toEye)), 0, 1e-9);
            // ... and the line crosses the wall plane z = 0 at the tile's corner.
            const double s = -nearP.z / dir.z;
            const glm::dvec3 onWall = nearP + s * dir;
            const auto rect = wall.tileRect(t);
            const double cornerX =
                (xy.x < 0 ? rect.x : rect.right()) - 1.0;  // canvas centre at x = 1 m
            EXPECT_NEAR(onWall.x, cornerX, 1e-9);
        }
    }
}

TEST(WallCamera, AnisotropicSpacingScalesThePhysicalSize) {
    const auto wall = makeWall(4, 2);
    // 64x64x32 voxels of 1x1x2 mm: a physical cube.
    const WallCamera cam(wall, {}, {64, 64, 64});
    ViewParams turned;
    turned.rotateDeg = {90, 0, 0};
    const auto a = *WallCamera(wall, turned, {64.0 * 1, 64.0 * 1, 32.0 * 2})
                        .projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(a.width, 200, 1e-9);
    EXPECT_NEAR(a.height, 200, 1e-9);
    ViewParams stretched;
    stretched.scale = {1, 0.5, 1};
    const auto b = *WallCamera(wall, stretched, {64, 64, 64})
                        .projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(b.width, 200, 1e-9);
    EXPECT_NEAR(b.height, 100, 1e-9);
    (void)cam;
}

TEST(WallCamera, PanMovesByCanvasFractions) {
    const auto wall = makeWall(4, 2);
    ViewParams v;
    v.pan = {0.25, 0.5, 0};
    v.zoom = 0.5;
    const auto r =
        *WallCamera(wall, v, {1, 1, 1}).projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(r.x + r.width / 2, 300, 1e-9);  // a quarter of 400 px right of the centre
    EXPECT_NEAR(r.y + r.height / 2, 0, 1e-9);   // half of 200 px up: the top edge
}

TEST(WallCamera, RotationIsRightHandedAboutTheVolumeCentre) {
    // 90 degrees about z turns object +x into world +y: the centre of the volume's +x face
    // moves from the right of the centre to above it.
    const auto wall = makeWall(4, 2);
    ViewParams v;
    v.rotateDeg = {0, 0, 90};
    const WallCamera cam(wall, v, {1, 1, 1});
    const glm::dvec4 p = cam.model() * glm::dvec4(1, 0.5, 0.5, 1);
    EXPECT_NEAR(p.x, 0, 1e-12);
    EXPECT_NEAR(p.y, 1, 1e-12);  // half the 2 m cube
    EXPECT_NEAR(p.z, 0, 1e-12);
    v.rotateDeg = {90, 0, 0};  // +y becomes +z (towards the viewer)
    const glm::dvec4 q = WallCamera(wall, v, {1, 1, 1}).model() * glm::dvec4(0.5, 1, 0.5, 1);
    EXPECT_NEAR(q.z, 1, 1e-12);
}
