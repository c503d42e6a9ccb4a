// VolumeRendererTest.cpp — analytic images of both methods on llvmpipe.
#include "voxwall/render/gl/VolumeRenderer.h"

#include <cmath>

#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render::test {
namespace {

RenderParams params(Method m, Mode mode = Mode::Composite) {
    RenderParams p;
    p.method = m;
    p.mode = mode;
    return p;
}

/// A way to draw a tile: one of GL's methods, or the CPU ray caster (same plan, same tolerances).
struct Backend {
    Method method;
    bool cpu = false;
};

class Methods : public ::testing::TestWithParam<Backend> {};

FloatImage draw(const Backend& b, const std::vector<std::byte>& vol, Vec3i dims,
                const TransferFunction& tf, const RenderParams& p, const glm::dmat4& m, int w,
                int h) {
    return b.cpu ? renderCpu(vol, dims, tf, p, m, w, h) : renderVolume(vol, dims, tf, p, m, w, h);
}

// A volume of constant density seen face-on: every ray crosses L = 1 volume unit of material,
// so the opacity is 1 - exp(-tau L) with tau = -ln(1 - alpha) / opacityUnit. Tolerance 0.002:
// the samples sum to L exactly (the stack is symmetric about the centre); what is left is float
// rounding of ~64 compositing steps.
TEST_P(Methods, ConstantCubeFaceOnHasAnalyticOpacity) {
    const Vec3i dims{32, 32, 32};
    const auto vol = makeVolume(dims, [](auto, auto, auto) { return uint8_t(200); });
    for (float alpha : {0.002f, 0.01f}) {
        RenderParams p = params(GetParam().method);
        const auto img = draw(GetParam(), vol, dims, constantTf(alpha), p, faceOn(), 32, 32);
        const double tau = -std::log(1.0 - alpha) / p.opacityUnit;
        const double expected = 1.0 - std::exp(-tau * 1.0);
        EXPECT_NEAR(img.at(16, 16)[3], expected, 0.002) << "alpha " << alpha;
        EXPECT_NEAR(img.at(16, 16)[0], expected, 0.002);  // white, premultiplied
        EXPECT_NEAR(img.at(1, 30)[3], expected, 0.002);   // the same at every pixel
    }
}

// One bright voxel, nearest-neighbour sampling, each voxel covering 2x2 pixels: exactly those
// 4 pixels light up.
TEST_P(Methods, MipOfOneBrightVoxelLightsExactlyItsPixels) {
    const Vec3i dims{16, 16, 16};
    const auto vol = makeVolume(
        dims, [](auto x, auto y, auto z) { return uint8_t(x == 5 && y == 9 && z == 3 ? 255 : 0); });
    RenderParams p = params(GetParam().method, Mode::Mip);
    p.interpolation = Interpolation::Nearest;
    const auto img =
        draw(GetParam(), vol, dims, TransferFunction::preset("gray"), p, faceOn(), 32, 32);
    int lit = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const bool expectLit = x / 2 == 5 && (31 - y) / 2 == 9;  // image rows go top-down
            const float v = img.at(x, y)[0];
            if (expectLit)
                EXPECT_NEAR(v, 1.0, 1e-3) << x << "," << y;
            else
                EXPECT_EQ(v, 0.0f) << x << "," << y;
            lit += v > 0;
        }
    EXPECT_EQ(lit, 4);
}

TEST_P(Methods, EmptyVolumeRendersBackground) {
    const Vec3i dims{16, 16, 16};
    const auto vol = makeVolume(dims, [](auto, auto, auto) { return uint8_t(0); });
    for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
        const auto img = draw(GetParam(), vol, dims, TransferFunction::preset("gray"),
                              params(GetParam().method, mode), faceOn(), 24, 24);
        const Image out = img.toImage({0.2f, 0.4f, 0.6f});
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                ASSERT_EQ(out.at(x, y)[0], 51) << modeName(mode);
                ASSERT_EQ(out.at(x, y)[2], 153) << modeName(mode);
            }
    }
}

glm::dmat4 obliqueView(view::Projection proj) {
    view::ViewParams v;
    v.rotateDeg = {30, -35, 10};
    v.projection = proj;
    return view::tileView(gridWall(1, 1, 64, 64), v, {1, 1, 1}, 0, 0).objectToClip;
}

// Both methods sample the same planes: the pictures differ only by blending order and float
// rounding. Tolerance: 3/255 per channel, PSNR above 45 dB.
TEST(VolumeRenderer, SliceAndRaycastAgree) {
    const Vec3i dims{48, 48, 48};
    const auto vol = smoothBlobs(dims);
    for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective}) {
        const auto m = obliqueView(proj);
        const auto tf = TransferFunction::preset("hot");
        const Image a = renderVolume(vol, dims, tf, params(Method::Slice), m, 64, 64).toImage();
        const Image b = renderVolume(vol, dims, tf, params(Method::Raycast), m, 64, 64).toImage();
        EXPECT_LE(maxDiff(a, b), 3);
        EXPECT_GT(psnr(a, b), 45.0);
        int lit = 0;
        for (size_t i = 0; i < a.rgba.size(); i += 4) lit += a.rgba[i] > 30;
        EXPECT_GT(lit, 300);  // a real picture, not two black squares
    }
}

// Empty-space skipping and early termination only save work: the picture stays the same, on the
// GL ray caster and on the CPU one.
TEST(VolumeRenderer, SkippingAndEarlyTerminationDoNotChangeThePicture) {
    const Vec3i dims{48, 48, 48};
    const auto vol = smoothBlobs(dims);
    const auto m = obliqueView(view::Projection::Orthographic);
    const auto tf = TransferFunction::preset("ct-soft");
    RenderParams fast = params(Method::Raycast), slow = fast;
    slow.emptySpaceSkipping = false;
    slow.earlyTermination = false;
    for (const Backend backend : {Backend{Method::Raycast}, Backend{Method::Raycast, true}})
        for (Mode mode : {Mode::Composite, Mode::Iso}) {
            fast.mode = slow.mode = mode;
            const Image a = draw(backend, vol, dims, tf, fast, m, 64, 64).toImage();
            const Image b = draw(backend, vol, dims, tf, slow, m, 64, 64).toImage();
            EXPECT_LE(maxDiff(a, b), 1) << modeName(mode) << (backend.cpu ? " cpu" : " gl");
        }
}

INSTANTIATE_TEST_SUITE_P(Both, Methods,
                         ::testing::Values(Backend{Method::Slice}, Backend{Method::Raycast},
                                           Backend{Method::Raycast, true}),
                         [](const auto& tp) {
                             return tp.param.cpu ? std::string("cpu")
                                                 : std::string(methodName(tp.param.method));
                         });

}  // namespace
}  // namespace voxwall::render::test
