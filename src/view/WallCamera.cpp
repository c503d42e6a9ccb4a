// WallCamera: volume transform, camera and per-tile projections.
#include "voxwall/view/WallCamera.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "voxwall/core/Error.h"

namespace voxwall::view {

WallCamera::WallCamera(const wall::Wall& wall, const ViewParams& params, glm::dvec3 volumeExtent)
    : mWall(wall),
      mCanvas(wall.canvas()),
      mPerspective(params.projection == Projection::Perspective) {
    params.validate("view");
    if (!(volumeExtent.x > 0 && volumeExtent.y > 0 && volumeExtent.z > 0))
        throw ValueError(fmt::format("volume extent {}x{}x{} must be positive", volumeExtent.x,
                                     volumeExtent.y, volumeExtent.z));
    const glm::dvec3 scaled = volumeExtent * params.scale;
    const double longest = std::max({scaled.x, scaled.y, scaled.z});
    const double s = params.zoom * mCanvas.height / longest;
    mAxisLengths = s * scaled;

    const glm::dvec3 pan{params.pan.x * mCanvas.width, params.pan.y * mCanvas.height,
                         params.pan.z * mCanvas.height};
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), pan);
    m = glm::rotate(m, glm::radians(params.rotateDeg.z), glm::dvec3(0, 0, 1));
    m = glm::rotate(m, glm::radians(params.rotateDeg.y), glm::dvec3(0, 1, 0));
    m = glm::rotate(m, glm::radians(params.rotateDeg.x), glm::dvec3(1, 0, 0));
    m = glm::scale(m, mAxisLengths);
    mModel = glm::translate(m, glm::dvec3(-0.5));

    // The volume's bounding sphere in world space.
    const double radius = 0.5 * glm::length(mAxisLengths);
    const double centreZ = pan.z;
    if (mPerspective) {
        mEye = params.eye.value_or(glm::dvec3(0, 0, wall.defaultViewingDistance()));
        mView = glm::translate(glm::dmat4(1.0), -mEye);
        const double d = mEye.z - centreZ;  // eye depth of the sphere's centre
        mNear = std::max(d - radius * 1.001, mEye.z * 1e-3);
        mFar = std::max(d + radius * 1.001, 2 * mNear);
    } else {
        mEye = {0, 0, centreZ + 2 * radius};
        mView = glm::translate(glm::dmat4(1.0), -mEye);
        mNear = radius;
        mFar = 3 * radius;
    }
    mWallProjection = projection(mCanvas);
}

glm::dmat4 WallCamera::projection(const wall::Rect& r) const {
    // Wall metres (canvas top-left origin, y down) -> world x/y (canvas centre, y up).
    const double x0 = r.x - (mCanvas.x + 0.5 * mCanvas.width);
    const double x1 = x0 + r.width;
    const double y1 = (mCanvas.y + 0.5 * mCanvas.height) - r.y;
    const double y0 = y1 - r.height;
    if (mPerspective) {
        // Off-axis frustum through the rectangle in the plane z = 0, seen from the eye.
        const double k = mNear / mEye.z;
        return glm::frustum((x0 - mEye.x) * k, (x1 - mEye.x) * k, (y0 - mEye.y) * k,
                            (y1 - mEye.y) * k, mNear, mFar);
    }
    return glm::ortho(x0 - mEye.x, x1 - mEye.x, y0 - mEye.y, y1 - mEye.y, mNear, mFar);
}

glm::dmat4 WallCamera::tileObjectToClip(const wall::Tile& tile) const {
    return projection(mWall.tileRect(tile)) * mView * mModel;
}

glm::dvec4 WallCamera::eyeToWallPixels(glm::dvec4 e) const {
    const glm::dvec4 clip = mWallProjection * e;
    const double ndcX = clip.x / clip.w, ndcY = clip.y / clip.w;
    const auto px = mWall.canvasPx();
    return {px[0] * (ndcX + 1) / 2, px[1] * (1 - ndcY) / 2, 0, 1};
}

std::optional<wall::Rect> WallCamera::projectBoxToWallPixels(glm::dvec3 lo, glm::dvec3 hi) const {
    const glm::dmat4 toEye = mView * mModel;
    glm::dvec4 corners[8];
    for (int i = 0; i < 8; ++i) {
        const glm::dvec3 p{(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
        corners[i] = toEye * glm::dvec4(p, 1.0);
    }
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    auto add = [&](glm::dvec4 e) {
        const glm::dvec4 w = eyeToWallPixels(e);
        x0 = std::min(x0, w.x), x1 = std::max(x1, w.x);
        y0 = std::min(y0, w.y), y1 = std::max(y1, w.y);
    };
    if (!mPerspective) {
        for (const auto& c : corners) add(c);
    } else {
        // Cut the box at the near plane: keep corners in front of it, and where an edge crosses
        // it, the crossing point. The convex part in front projects inside these points' hull,
        // so their bounding rectangle is exact; the part behind the eye is never projected.
        auto depth = [](const glm::dvec4& e) { return -e.z; };
        for (const auto& c : corners)
            if (depth(c) >= mNear) add(c);
        for (int i = 0; i < 8; ++i)
            for (int bit = 1; bit < 8; bit <<= 1) {
                if (i & bit) continue;
                const glm::dvec4 a = corners[i], b = corners[i | bit];
                const double da = depth(a) - mNear, db = depth(b) - mNear;
                if ((da < 0) != (db < 0)) add(a + (b - a) * (da / (da - db)));
            }
    }
    if (!(x0 <= x1)) return std::nullopt;
    return wall::Rect{x0, y0, x1 - x0, y1 - y0};
}

double WallCamera::minDepth(glm::dvec3 lo, glm::dvec3 hi) const {
    const glm::dmat4 toEye = mView * mModel;
    double d = INFINITY;
    for (int i = 0; i < 8; ++i) {
        const glm::dvec3 p{(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
        d = std::min(d, -(toEye * glm::dvec4(p, 1.0)).z);
    }
    return std::max(d, mNear);
}

double WallCamera::worldLengthToPixels(double worldLength, double depth) const {
    const double pitch = std::min(mWall.pitchX(), mWall.pitchY());
    // A length at eye depth `depth` appears on the wall plane (depth eye.z) magnified by
    // eye.z/depth.
    const double magnification = mPerspective ? mEye.z / depth : 1.0;
    return worldLength * magnification / pitch;
}

}  // namespace voxwall::view
