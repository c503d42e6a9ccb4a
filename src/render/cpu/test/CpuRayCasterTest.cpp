// CpuRayCasterTest.cpp — the CPU backend beyond the analytic cases it shares with GL
// (VolumeRendererTest's Methods suite runs those on every backend): perspective opacity, iso
// radius, the same tile drawn by both backends, sample types, threads.
#include "voxwall/render/cpu/CpuRayCaster.h"

#include <cmath>
#include <cstring>
#include <filesystem>

#include <hwy/targets.h>

#include "voxwall/io/Phantom.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render::test {
namespace {

RenderParams params(Mode mode = Mode::Composite) {
    RenderParams p;
    p.method = Method::Raycast;
    p.mode = mode;
    p.jitter = true;  // both backends jitter their rays the same way
    return p;
}

glm::dmat4 obliqueView(view::Projection proj, int w = 64, int h = 64) {
    view::ViewParams v;
    v.rotateDeg = {30, -35, 10};
    v.projection = proj;
    return view::tileView(gridWall(1, 1, w, h), v, {1, 1, 1}, 0, 0).objectToClip;
}

double meanDiff(const Image& a, const Image& b) {
    double sum = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) sum += std::abs(int(a.rgba[i]) - int(b.rgba[i]));
    return sum / double(a.rgba.size());
}

// The same in perspective: the per-sample correction (pow) instead of the corrected table. A
// ray through the centre of a face-on perspective view crosses L = 1 as well.
TEST(CpuRayCaster, ConstantCubeInPerspectiveHasAnalyticOpacityOnAxis) {
    const Vec3i dims{32, 32, 32};
    const auto vol = makeVolume(dims, [](auto, auto, auto) { return uint8_t(200); });
    view::ViewParams v;
    v.projection = view::Projection::Perspective;
    const auto m = view::tileView(gridWall(1, 1, 32, 32), v, {1, 1, 1}, 0, 0).objectToClip;
    const float alpha = 0.01f;
    const RenderParams p = params();
    const auto img = renderCpu(vol, dims, constantTf(alpha), p, m, 32, 32);
    const double expected = 1.0 - std::exp(std::log(1.0 - alpha) / p.opacityUnit);
    // Pixel (16, 16)'s centre is half a pixel off the axis: the path differs by < 1e-4.
    EXPECT_NEAR(img.at(16, 16)[3], expected, 0.002);
}

// A cone of values falling linearly from the centre, v = 255 (1 - r / 24): the iso surface at
// v = 0.5 is the sphere r = 12 voxels. Face-on, one pixel per voxel, it covers pi r^2 pixels,
// and the pixel at its centre faces the headlight (diffuse 1: colour + 0.25 specular).
TEST(CpuRayCaster, IsoSurfaceOfASphereHasItsRadius) {
    const Vec3i dims{48, 48, 48};
    const auto vol = makeVolume(dims, [](int64_t x, int64_t y, int64_t z) {
        const double r =
            std::sqrt((x + 0.5 - 24) * (x + 0.5 - 24) + (y + 0.5 - 24) * (y + 0.5 - 24) +
                      (z + 0.5 - 24) * (z + 0.5 - 24));
        return uint8_t(std::lround(std::clamp(255.0 * (1.0 - r / 24.0), 0.0, 255.0)));
    });
    RenderParams p = params(Mode::Iso);
    p.iso = 0.5;
    const auto img = renderCpu(vol, dims, TransferFunction::preset("gray"), p, faceOn(), 48, 48);
    int lit = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) lit += img.at(x, y)[3] > 0.5f;
    const double expected = M_PI * 12.0 * 12.0;  // 452 pixels
    EXPECT_NEAR(lit, expected, 0.04 * expected);
    // The gray TF's colour at 0.5 is 0.5: centre pixel 0.5 * 1.0 + 0.25.
    EXPECT_NEAR(img.at(24, 24)[0], 0.75, 0.03);
    EXPECT_NEAR(img.at(24, 24)[3], 1.0, 1e-6);
    // Away from the centre the surface tilts away: darker, as diffuse = cos(angle).
    EXPECT_LT(img.at(24 + 10, 24)[0], img.at(24, 24)[0] - 0.1f);
}

// The whole point of one Sampling plan: the CPU and GL ray casters draw the same tile, within
// a mean difference of 2/255 and a PSNR of 40 dB, every mode, both projections.
TEST(CpuRayCaster, AgreesWithTheGlRayCaster) {
    const Vec3i dims{48, 48, 48};
    const auto vol = smoothBlobs(dims);
    const auto tf = TransferFunction::preset("hot");
    for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective})
        for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
            const auto m = obliqueView(proj);
            const Image gl = renderVolume(vol, dims, tf, params(mode), m, 64, 64).toImage();
            const Image cpu = renderCpu(vol, dims, tf, params(mode), m, 64, 64).toImage();
            const std::string what = fmt::format("{} {}", modeName(mode), int(proj));
            EXPECT_LE(meanDiff(gl, cpu), 2.0) << what;
            EXPECT_GE(psnr(gl, cpu), 40.0) << what;
            int lit = 0;
            for (size_t i = 0; i < cpu.rgba.size(); i += 4) lit += cpu.rgba[i] > 30;
            EXPECT_GT(lit, 200) << what;  // a real picture, not two black squares
        }
}

/// All slices of a reader's volume.
std::vector<std::byte> readAll(io::VolumeReader& r) {
    std::vector<std::byte> v(size_t(r.info().sliceBytes()) * size_t(r.info().dims.z));
    r.readSlices(0, r.info().dims.z, v);
    return v;
}

// The same on real data: the MRI head (Debian's mricron-data, the ch2 template) with the mri TF
// and the Shepp-Logan phantom with ct-soft, every mode, both projections, with jittered rays.
// The same tolerance (mean difference <= 2/255, PSNR >= 40 dB) but for iso on the MRI head.
TEST(CpuRayCaster, AgreesWithTheGlRayCasterOnTheMriHeadAndThePhantom) {
    ASSERT_TRUE(std::filesystem::exists(VOXWALL_MRI_HEAD)) << "mricron-data is a test dependency";
    struct Case {
        std::string name;
        std::vector<std::byte> samples;
        Vec3i dims;
        TransferFunction tf;
    };
    std::vector<Case> cases;
    {
        auto r = io::openVolume(VOXWALL_MRI_HEAD, {});
        ASSERT_EQ(r->info().sampleType, SampleType::UInt8);
        cases.push_back({"mri", readAll(*r), r->info().dims, TransferFunction::preset("mri")});
    }
    {
        auto r = io::sheppLogan3D({96, 96, 96});
        cases.push_back(
            {"phantom", readAll(*r), r->info().dims, TransferFunction::preset("ct-soft")});
    }
    for (const Case& cs : cases)
        for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective})
            for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
                const auto m = obliqueView(proj, 96, 80);
                const Image gl =
                    renderVolume(cs.samples, cs.dims, cs.tf, params(mode), m, 96, 80).toImage();
                const Image cpu =
                    renderCpu(cs.samples, cs.dims, cs.tf, params(mode), m, 96, 80).toImage();
                const std::string what =
                    fmt::format("{} {} {}", cs.name, modeName(mode), int(proj));
                EXPECT_LE(meanDiff(gl, cpu), 2.0) << what;
                // Iso on the MRI head is the exception: its surface runs through noise, where
                // a sample's last bits decide whether a grazing ray hits, and the shading is a
                // gradient of noise (measured on 96x80: 0.2% of pixels hit in one backend only,
                // PSNR 26-28 dB; the same with the scalar loop, so not the SIMD path).
                const bool noisyIso = cs.name == "mri" && mode == Mode::Iso;
                EXPECT_GE(psnr(gl, cpu), noisyIso ? 25.0 : 40.0) << what;
                std::printf("%s: mean diff %.3f/255, PSNR %.1f dB\n", what.c_str(),
                            meanDiff(gl, cpu), psnr(gl, cpu));
                int lit = 0;
                for (size_t i = 0; i < cpu.rgba.size(); i += 4) lit += cpu.rgba[i] > 30;
                EXPECT_GT(lit, 300) << what;
            }
}

// The Highway loop (CpuRayCasterSimd.cpp) draws what the scalar loop draws, on every SIMD
// target Highway compiled that this CPU runs (each forced in turn), for both sample types,
// every mode, both projections, with and without empty-space skipping.
TEST(CpuRayCaster, SimdLoopMatchesTheScalarLoopOnEveryTarget) {
    const Vec3i dims{40, 36, 44};
    const auto vol8 = smoothBlobs(dims);
    std::vector<std::byte> vol16(vol8.size() * 2);
    for (size_t i = 0; i < vol8.size(); ++i) {
        const uint16_t v = uint16_t(uint16_t(vol8[i]) * 257 + (i % 7));
        std::memcpy(&vol16[i * 2], &v, 2);
    }
    const auto targets = hwy::SupportedAndGeneratedTargets();
    ASSERT_FALSE(targets.empty());
    auto draw = [&](const std::vector<std::byte>& vol, SampleType type, Mode mode,
                    const glm::dmat4& m, bool simd, bool skip) {
        VolumeInfo info{dims, glm::dvec3(1.0), type, {0, double(sampleMax(type))}};
        CpuRayCaster caster(info);
        caster.setTransferFunction(TransferFunction::preset("hot"));
        caster.setSimd(simd);
        RenderParams p = params(mode);
        p.emptySpaceSkipping = skip;
        FloatImage img{60, 52, std::vector<float>(60 * 52 * 4, 0.0f)};
        caster.render(placeLevel(type, 0, {{0, 0, 0}, dims}, dims), vol, m, p, img);
        return img.toImage();
    };
    int compared = 0;
    for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective})
        for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso})
            for (SampleType type : {SampleType::UInt8, SampleType::UInt16})
                for (bool skip : {false, true}) {
                    const auto m = obliqueView(proj, 60, 52);
                    const auto& vol = type == SampleType::UInt8 ? vol8 : vol16;
                    const Image scalar = draw(vol, type, mode, m, false, skip);
                    for (int64_t target : targets) {
                        hwy::SetSupportedTargetsForTest(target);
                        EXPECT_EQ(CpuRayCaster::simdTarget(), hwy::TargetName(target));
                        const Image simd = draw(vol, type, mode, m, true, skip);
                        EXPECT_LE(maxDiff(scalar, simd), 1)
                            << hwy::TargetName(target) << " " << modeName(mode) << " " << int(proj)
                            << " " << sampleTypeName(type) << " skip " << skip;
                        ++compared;
                    }
                    hwy::SetSupportedTargetsForTest(0);
                }
    EXPECT_GE(compared, 24);
}

// uint16 samples v * 257 are the uint8 volume v scaled to the wider type: the same picture.
TEST(CpuRayCaster, Uint16SamplesRenderLikeTheirUint8Equivalent) {
    const Vec3i dims{32, 32, 32};
    const auto vol8 = smoothBlobs(dims);
    std::vector<std::byte> vol16(vol8.size() * 2);
    for (size_t i = 0; i < vol8.size(); ++i) {
        const uint16_t v = uint16_t(uint16_t(vol8[i]) * 257);
        std::memcpy(&vol16[i * 2], &v, 2);
    }
    const auto m = obliqueView(view::Projection::Perspective);
    const auto tf = TransferFunction::preset("hot");
    for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
        const Image a = renderCpu(vol8, dims, tf, params(mode), m, 48, 48).toImage();
        const Image b =
            renderCpu(vol16, dims, tf, params(mode), m, 48, 48, SampleType::UInt16).toImage();
        EXPECT_LE(maxDiff(a, b), 1) << modeName(mode);
    }
}

// A tile's picture does not depend on how many threads drew it (blocks are independent),
// bit for bit, in both loops.
TEST(CpuRayCaster, OneThreadAndManyDrawTheSamePicture) {
    const Vec3i dims{32, 32, 32};
    const auto vol = smoothBlobs(dims);
    const auto m = obliqueView(view::Projection::Perspective, 70, 50);
    VolumeInfo info{dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}};
    ThreadPool one(1), three(3), four(4);
    std::vector<float> pictures[4];
    int i = 0;
    for (auto [pool, simd] : {std::pair{&one, true}, std::pair{&four, true},
                              std::pair{&three, false}, std::pair{&one, false}}) {
        CpuRayCaster caster(info, pool);
        caster.setSimd(simd);
        caster.setTransferFunction(TransferFunction::preset("mri"));
        FloatImage img{70, 50, std::vector<float>(70 * 50 * 4, 0.0f)};
        caster.render(placeLevel(SampleType::UInt8, 0, {{0, 0, 0}, dims}, dims), vol, m, params(),
                      img);
        EXPECT_GT(caster.lastSampleCount(), 70u * 50u);
        pictures[i++] = img.rgba;
    }
    EXPECT_EQ(pictures[0], pictures[1]);  // the Highway loop
    EXPECT_EQ(pictures[2], pictures[3]);  // the scalar loop
}

}  // namespace
}  // namespace voxwall::render::test
