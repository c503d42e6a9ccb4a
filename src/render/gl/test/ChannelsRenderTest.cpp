// ChannelsRenderTest.cpp — colour and multi-channel volumes (Channels.h) drawn through
// TileBackend by both backends: analytic pictures (a red cube in a transparent rgba volume, an
// rgb cube with opacity from a luminance TF, MIP picking the brightest luminance, channels
// turned off, additive and max blending), the CPU and GL backends agreeing, and the checks of
// setChannels.
#include <cmath>
#include <functional>
#include <map>
#include <tuple>

#include "voxwall/core/Error.h"
#include "voxwall/render/CellVisibility.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/cpu/CpuBackend.h"
#include "voxwall/render/cpu/CpuRayCaster.h"
#include "voxwall/render/gl/EglContext.h"
#include "voxwall/render/gl/GlBackend.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/test/TestData.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render::test {
namespace {

/// A C-channel volume of one sample type, interleaved.
struct Vol {
    Vec3i dims;
    int channels;
    SampleType type;
    std::vector<std::byte> samples;
};

/// f(x, y, z, out) writes the C stored values of voxel (x, y, z).
Vol makeChannels(Vec3i d, int nch, SampleType type,
                 const std::function<void(int64_t, int64_t, int64_t, uint16_t*)>& f) {
    Vol v{d, nch, type, {}};
    const size_t sb = sampleBytes(type);
    v.samples.resize(size_t(d.product()) * size_t(nch) * sb);
    std::vector<uint16_t> px(static_cast<size_t>(nch));
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x) {
                f(x, y, z, px.data());
                const size_t i = size_t((z * d.y + y) * d.x + x) * size_t(nch);
                for (int c = 0; c < nch; ++c) {
                    if (sb == 1)
                        v.samples[i + size_t(c)] = std::byte(px[size_t(c)]);
                    else
                        std::memcpy(&v.samples[(i + size_t(c)) * 2], &px[size_t(c)], 2);
                }
            }
    return v;
}

/// One channel of v as a grey volume.
Vol channelOf(const Vol& v, int c) {
    return makeChannels(v.dims, 1, v.type, [&](int64_t x, int64_t y, int64_t z, uint16_t* out) {
        const size_t i = size_t((z * v.dims.y + y) * v.dims.x + x) * size_t(v.channels) + size_t(c);
        if (v.type == SampleType::UInt8)
            out[0] = uint16_t(v.samples[i]);
        else
            std::memcpy(out, &v.samples[i * 2], 2);
    });
}

/// A backend for this volume, made current. GL backends are kept for the whole test binary, like
/// context(): destroying one terminates the EGL display that every context of the process shares.
TileBackend* backend(Renderer r, const VolumeInfo& info) {
    static std::map<std::tuple<Renderer, int64_t, int64_t, int64_t, SampleType, int>,
                    std::unique_ptr<TileBackend>>* kept =
        new std::map<std::tuple<Renderer, int64_t, int64_t, int64_t, SampleType, int>,
                     std::unique_ptr<TileBackend>>();
    if (r == Renderer::Gl) setenv("LP_NUM_THREADS", "2", 0);  // as context() has it
    auto& b = (*kept)[{r, info.dims.x, info.dims.y, info.dims.z, info.sampleType, info.channels}];
    if (!b)
        b = r == Renderer::Gl
                ? makeGlBackend(std::make_unique<EglContext>(GlPlatform::Auto), false, info)
                : makeCpuBackend(info);
    b->makeCurrent();
    return b.get();
}

/// A way to draw a tile: a backend and, on GL, a method (the CPU backend ray casts every method).
struct Way {
    Renderer renderer;
    Method method = Method::Raycast;
};

/// The empty-space map a draw is given: none, the volume's own per-channel ranges (cells of 8^3),
/// or one that calls every cell [0, 0] whatever the volume holds.
enum class MapKind { None, True, AllZero };

/// Draws the whole volume at level 0 through the backend for its kind.
FloatImage drawWith(Renderer r, const Vol& v, const ChannelSettings& cs, const TransferFunction& tf,
                    const RenderParams& p, const glm::dmat4& m, int w, int h,
                    MapKind map = MapKind::None);

/// The same, the way `way` draws.
FloatImage drawWith(const Way& way, const Vol& v, const ChannelSettings& cs,
                    const TransferFunction& tf, RenderParams p, const glm::dmat4& m, int w, int h,
                    MapKind map = MapKind::None) {
    p.method = way.method;
    return drawWith(way.renderer, v, cs, tf, p, m, w, h, map);
}

/// The same, with the empty-space map `esm` (or none).
FloatImage drawWith(Renderer r, const Vol& v, const ChannelSettings& cs, const TransferFunction& tf,
                    const RenderParams& p, const glm::dmat4& m, int w, int h,
                    std::shared_ptr<EmptySpaceMap> esm);

FloatImage drawWith(Renderer r, const Vol& v, const ChannelSettings& cs, const TransferFunction& tf,
                    const RenderParams& p, const glm::dmat4& m, int w, int h, MapKind map) {
    std::shared_ptr<EmptySpaceMap> esm;
    if (map == MapKind::True)
        esm = std::make_shared<EmptySpaceMap>(
            EmptySpaceMap::fromSamples(v.dims, v.type, v.samples, 8, v.channels));
    else if (map == MapKind::AllZero)
        esm = std::make_shared<EmptySpaceMap>(v.dims, Vec3i{8, 8, 8}, v.channels);
    return drawWith(r, v, cs, tf, p, m, w, h, std::move(esm));
}

FloatImage drawWith(Renderer r, const Vol& v, const ChannelSettings& cs, const TransferFunction& tf,
                    const RenderParams& p, const glm::dmat4& m, int w, int h,
                    std::shared_ptr<EmptySpaceMap> esm) {
    VolumeInfo info{v.dims, glm::dvec3(1.0), v.type, {0, double(sampleMax(v.type))}, v.channels};
    TileBackend* b = backend(r, info);
    b->setTransferFunction(tf);
    b->setChannels(cs);
    b->setEmptySpaceMap(std::move(esm));
    auto tv = b->upload(LevelData{0, {{0, 0, 0}, v.dims}, v.type, v.channels, v.samples});
    b->begin(w, h);
    b->draw(*tv, m, p);
    return b->read();
}

ChannelSettings colourSettings(Interpretation i, double hi = 255) {
    ChannelSettings cs;
    cs.interpretation = i;
    cs.window = {0, hi};
    return cs;
}

ChannelStyle style(std::string name, std::array<float, 3> colour, TransferFunction tf) {
    ChannelStyle s;
    s.name = std::move(name);
    s.colour = colour;
    s.tf = std::move(tf);
    return s;
}

/// A TF of constant colour and alpha.
TransferFunction flatTf(std::array<float, 3> c, float a) {
    return TransferFunction("flat", {{0.0, c[0], c[1], c[2], a}, {1.0, c[0], c[1], c[2], a}});
}

RenderParams nearestFaceOn(Mode mode = Mode::Composite) {
    RenderParams p;
    p.mode = mode;
    p.interpolation = Interpolation::Nearest;
    return p;
}

double maxAbsDiff(const FloatImage& a, const FloatImage& b) {
    double d = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        d = std::max(d, double(std::abs(a.rgba[i] - b.rgba[i])));
    return d;
}

double meanDiff(const Image& a, const Image& b) {
    double sum = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) sum += std::abs(int(a.rgba[i]) - int(b.rgba[i]));
    return sum / double(a.rgba.size());
}

bool inCube(int64_t x, int64_t y, int64_t z) {
    return x >= 8 && x < 24 && y >= 8 && y < 24 && z >= 8 && z < 24;
}

class Channels : public ::testing::TestWithParam<Way> {};

// A red cube (voxels [8, 24)^3, A = 3) in a transparent rgba volume, face-on, nearest: the
// samples inside sum to L = 0.5 volume units exactly (32 planes of 1/64), so R = alpha =
// 1 - (1 - a)^(L / opacityUnit) with a = 3/255, and G = B = 0 everywhere. Drawn with the volume's
// empty-space map: GL ray casting leaps the transparent cells around the cube.
TEST_P(Channels, RedCubeInATransparentRgbaVolumeIsPureRed) {
    const Vec3i dims{32, 32, 32};
    const Vol v = makeChannels(dims, 4, SampleType::UInt8, [](auto x, auto y, auto z, auto* o) {
        const bool in = inCube(x, y, z);
        o[0] = in ? 255 : 0, o[1] = 0, o[2] = 0, o[3] = in ? 3 : 0;
    });
    const RenderParams p = nearestFaceOn();
    const auto img = drawWith(GetParam(), v, colourSettings(Interpretation::Rgba),
                              TransferFunction::preset("gray"), p, faceOn(), 32, 32, MapKind::True);
    const double a = 3.0 / 255.0;
    const double expected = 1.0 - std::pow(1.0 - a, 0.5 / p.opacityUnit);
    for (auto [x, y] : {std::pair{16, 16}, {9, 22}, {23, 8}}) {
        EXPECT_NEAR(img.at(x, y)[3], expected, 0.002) << x << "," << y;
        EXPECT_NEAR(img.at(x, y)[0], expected, 0.002);
        EXPECT_EQ(img.at(x, y)[1], 0.0f);
        EXPECT_EQ(img.at(x, y)[2], 0.0f);
    }
    for (auto [x, y] : {std::pair{2, 2}, {30, 16}, {16, 6}})
        for (int k = 0; k < 4; ++k) EXPECT_EQ(img.at(x, y)[k], 0.0f) << x << "," << y;
}

// rgb: the colour from the data, the opacity from the TF's alpha over the luminance. The cube
// (200, 100, 50) has Y = 117.65; the TF's alpha ramps 0 -> 0.02 over [0, 255] (its colour, blue,
// is not used), so a = 0.02 Y / 255 and the pixel is (200, 100, 50) / 255 * alpha.
TEST_P(Channels, RgbTakesItsColourFromTheDataAndItsOpacityFromALuminanceTf) {
    const Vec3i dims{32, 32, 32};
    const Vol v = makeChannels(dims, 3, SampleType::UInt8, [](auto x, auto y, auto z, auto* o) {
        const bool in = inCube(x, y, z);
        o[0] = in ? 200 : 0, o[1] = in ? 100 : 0, o[2] = in ? 50 : 0;
    });
    const TransferFunction tf("ramp", {{0.0, 0, 0, 1, 0}, {1.0, 0, 0, 1, 0.02f}});
    const RenderParams p = nearestFaceOn();
    const auto img = drawWith(GetParam(), v, colourSettings(Interpretation::Rgb), tf, p, faceOn(),
                              32, 32, MapKind::True);
    const double y = 0.2126 * 200 + 0.7152 * 100 + 0.0722 * 50;
    const double alpha = 1.0 - std::pow(1.0 - 0.02 * y / 255.0, 0.5 / p.opacityUnit);
    EXPECT_NEAR(img.at(16, 16)[3], alpha, 0.002);
    EXPECT_NEAR(img.at(16, 16)[0], 200.0 / 255.0 * alpha, 0.002);
    EXPECT_NEAR(img.at(16, 16)[1], 100.0 / 255.0 * alpha, 0.002);
    EXPECT_NEAR(img.at(16, 16)[2], 50.0 / 255.0 * alpha, 0.002);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(img.at(3, 3)[k], 0.0f);
}

// MIP on rgb keeps the sample of largest luminance: along every ray through the slabs red
// (255, 0, 0; Y 54), blue (0, 0, 255; Y 18) and green (0, 200, 0; Y 143), the pixel is the green
// slab's colour, opaque, though red and blue have larger single channels.
TEST_P(Channels, MipOnRgbPicksTheColourOfTheBrightestLuminance) {
    const Vec3i dims{32, 32, 32};
    const Vol v = makeChannels(dims, 3, SampleType::UInt8, [](auto, auto, auto z, auto* o) {
        o[0] = z >= 20 && z < 28 ? 255 : 0;  // nearest the viewer (z = 1 is nearest)
        o[1] = z >= 4 && z < 12 ? 200 : 0;
        o[2] = z >= 12 && z < 20 ? 255 : 0;
    });
    const auto img =
        drawWith(GetParam(), v, colourSettings(Interpretation::Rgb),
                 TransferFunction::preset("gray"), nearestFaceOn(Mode::Mip), faceOn(), 32, 32);
    for (auto [x, y] : {std::pair{16, 16}, {0, 0}, {31, 5}}) {
        EXPECT_NEAR(img.at(x, y)[0], 0.0, 1e-6);
        EXPECT_NEAR(img.at(x, y)[1], 200.0 / 255.0, 1e-3);
        EXPECT_NEAR(img.at(x, y)[2], 0.0, 1e-6);
        EXPECT_NEAR(img.at(x, y)[3], 1.0, 1e-6);
    }
}

/// Two channels, green and magenta blobs side by side (not overlapping).
Vol greenMagenta(SampleType type) {
    const Vec3i dims{40, 32, 32};
    const double s = type == SampleType::UInt8 ? 1.0 : 257.0;
    return makeChannels(dims, 2, type, [s](auto x, auto y, auto z, auto* o) {
        auto blob = [&](double cx) {
            const double r2 = (x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - 16) * (y + 0.5 - 16) +
                              (z + 0.5 - 16) * (z + 0.5 - 16);
            return uint16_t(std::lround(s * std::max(0.0, 230.0 * (1.0 - r2 / 64.0))));
        };
        o[0] = blob(10), o[1] = blob(30);
    });
}

ChannelSettings greenMagentaSettings(double hi, bool g, bool m, ChannelBlend blend) {
    ChannelSettings cs;
    cs.interpretation = Interpretation::Multichannel;
    cs.blend = blend;
    cs.channels = {style("green", {0, 1, 0}, channelRamp({0, 1, 0})),
                   style("magenta", {1, 0, 1}, channelRamp({1, 0, 1}))};
    for (auto& c : cs.channels) {
        c.tf.scaleOpacity(0.05);
        c.tf.setWindow(0, hi);
    }
    cs.channels[0].visible = g;
    cs.channels[1].visible = m;
    return cs;
}

// Turning a channel off removes exactly its picture: with one of green / magenta hidden the
// image equals that channel drawn alone as a grey volume with the channel's TF; hidden channels
// leave no trace of their colour; both shown are the sum of the two, clamped to 1. Every mode,
// both sample types, an oblique view with jittered trilinear rays.
TEST_P(Channels, TurningAChannelOffRemovesExactlyItsColour) {
    view::ViewParams vp;
    vp.rotateDeg = {20, -30, 0};
    const auto m =
        view::tileView(voxwall::test::gridWall(1, 1, 48, 40), vp, {1.25, 1, 1}, 0, 0).objectToClip;
    for (SampleType type : {SampleType::UInt8, SampleType::UInt16})
        for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
            const Vol v = greenMagenta(type);
            const double hi = sampleMax(type);
            RenderParams p;
            p.mode = mode;
            p.jitter = true;
            p.iso = 0.4;
            const std::string what = fmt::format("{} {}", sampleTypeName(type), modeName(mode));
            auto multi = [&](bool g, bool mg) {
                return drawWith(GetParam(), v,
                                greenMagentaSettings(hi, g, mg, ChannelBlend::Additive), {}, p, m,
                                48, 40);
            };
            const auto both = multi(true, true), green = multi(true, false),
                       magenta = multi(false, true), none = multi(false, false);
            const auto cs = greenMagentaSettings(hi, true, true, ChannelBlend::Additive);
            const auto greyG =
                drawWith(GetParam(), channelOf(v, 0), {}, cs.channels[0].tf, p, m, 48, 40);
            const auto greyM =
                drawWith(GetParam(), channelOf(v, 1), {}, cs.channels[1].tf, p, m, 48, 40);
            EXPECT_LE(maxAbsDiff(green, greyG), 1e-3) << what;
            EXPECT_LE(maxAbsDiff(magenta, greyM), 1e-3) << what;
            double gSum = 0, mSum = 0, noneSum = 0, sumErr = 0;
            for (size_t i = 0; i < both.rgba.size(); i += 4) {
                if (mode != Mode::Iso) {                     // iso adds a white specular highlight
                    EXPECT_EQ(green.rgba[i], 0.0f) << what;  // no red, no blue
                    EXPECT_EQ(green.rgba[i + 2], 0.0f) << what;
                    EXPECT_EQ(magenta.rgba[i + 1], 0.0f) << what;  // no green
                }
                gSum += green.rgba[i + 1];
                mSum += magenta.rgba[i];
                for (size_t k = 0; k < 4; ++k) {
                    noneSum += none.rgba[i + k];
                    // Additive: the sum, clamped to 1 (MIP and iso pictures are opaque).
                    const float sum = std::min(green.rgba[i + k] + magenta.rgba[i + k], 1.0f);
                    sumErr = std::max(sumErr, double(std::abs(both.rgba[i + k] - sum)));
                }
            }
            EXPECT_GT(gSum, 20.0) << what;  // real pictures
            EXPECT_GT(mSum, 20.0) << what;
            EXPECT_EQ(noneSum, 0.0) << what;
            EXPECT_LE(sumErr, 1e-5) << what;
        }
}

// Overlapping channels: constant green (a = 0.002) and magenta (a = 0.004) over the whole
// volume, face-on, so every ray crosses L = 1: alpha_c = 1 - (1 - a_c)^(L / opacityUnit),
// 0.401 and 0.641. Additive: (a_m, a_g, a_m, min(a_g + a_m, 1) = 1); max: (a_m, a_g, a_m, a_m).
TEST_P(Channels, AdditiveAndMaxBlendingGiveTheAnalyticSumsAndMaxima) {
    const Vec3i dims{32, 32, 32};
    const Vol v = makeChannels(dims, 2, SampleType::UInt8,
                               [](auto, auto, auto, auto* o) { o[0] = 255, o[1] = 255; });
    const RenderParams p = nearestFaceOn();
    const double ag = 1.0 - std::pow(1.0 - 0.002, 1.0 / p.opacityUnit);
    const double am = 1.0 - std::pow(1.0 - 0.004, 1.0 / p.opacityUnit);
    for (ChannelBlend blend : {ChannelBlend::Additive, ChannelBlend::Max}) {
        ChannelSettings cs;
        cs.interpretation = Interpretation::Multichannel;
        cs.blend = blend;
        cs.channels = {style("g", {0, 1, 0}, flatTf({0, 1, 0}, 0.002f)),
                       style("m", {1, 0, 1}, flatTf({1, 0, 1}, 0.004f))};
        const auto img = drawWith(GetParam(), v, cs, {}, p, faceOn(), 32, 32, MapKind::True);
        const double alpha = blend == ChannelBlend::Additive ? 1.0 : am;
        for (auto [x, y] : {std::pair{16, 16}, {1, 30}}) {
            EXPECT_NEAR(img.at(x, y)[0], am, 0.002) << blendName(blend);
            EXPECT_NEAR(img.at(x, y)[1], ag, 0.002) << blendName(blend);
            EXPECT_NEAR(img.at(x, y)[2], am, 0.002) << blendName(blend);
            EXPECT_NEAR(img.at(x, y)[3], alpha, 0.002) << blendName(blend);
        }
    }
}

/// nch smooth blobs, one per channel, each centred elsewhere (stored values up to 0.9 vmax).
Vol blobs(int nch, SampleType type) {
    const Vec3i dims{40, 36, 32};
    const double vmax = sampleMax(type);
    return makeChannels(dims, nch, type, [&](auto x, auto y, auto z, auto* o) {
        for (int c = 0; c < nch; ++c) {
            const double a = 2.0 * M_PI * c / nch;
            const double cx = 20 + 8 * std::cos(a), cy = 18 + 8 * std::sin(a), cz = 16 + c % 3;
            const double r2 = ((x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy) +
                               (z + 0.5 - cz) * (z + 0.5 - cz)) /
                              100.0;
            o[c] = uint16_t(std::lround(0.9 * vmax * std::exp(-r2)));
        }
    });
}

/// Calls f(volume, settings, tf, objectToClip, params, what) for rgb, rgba and multichannel (2, 3
/// and 6 channels: six use two textures on GL), uint8 and uint16, every mode, both projections,
/// an oblique view, additive (max for 3 channels); `types`: the sample types.
template <class F>
void forEachColourCase(bool jitter, std::initializer_list<SampleType> types, F f) {
    const std::array<float, 3> colours[] = {{0, 1, 0}, {1, 0, 1}, {0, 1, 1},
                                            {1, 1, 0}, {1, 0, 0}, {0, 0, 1}};
    struct Case {
        Interpretation interp;
        int nch;
    };
    for (Case k : {Case{Interpretation::Rgb, 3}, Case{Interpretation::Rgba, 4},
                   Case{Interpretation::Multichannel, 2}, Case{Interpretation::Multichannel, 3},
                   Case{Interpretation::Multichannel, 6}})
        for (SampleType type : types) {
            const Vol v = blobs(k.nch, type);
            const double vmax = sampleMax(type);
            ChannelSettings cs = colourSettings(k.interp, vmax);
            cs.blend = k.nch == 3 ? ChannelBlend::Max : ChannelBlend::Additive;
            if (k.interp == Interpretation::Multichannel)
                for (int c = 0; c < k.nch; ++c) {
                    cs.channels.push_back(style("c", colours[c], channelRamp(colours[c])));
                    cs.channels.back().tf.scaleOpacity(0.3);
                    cs.channels.back().tf.setWindow(0.1 * vmax, 0.9 * vmax);
                }
            // rgb: opacity from a ramp over the luminance.
            const TransferFunction tf("ramp", {{0.0, 1, 1, 1, 0}, {1.0, 1, 1, 1, 0.5f}});
            for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective})
                for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
                    view::ViewParams vp;
                    vp.rotateDeg = {30, -35, 10};
                    vp.projection = proj;
                    const auto m = view::tileView(voxwall::test::gridWall(1, 1, 64, 56), vp,
                                                  {1.25, 1.125, 1}, 0, 0)
                                       .objectToClip;
                    RenderParams p;
                    p.mode = mode;
                    p.jitter = jitter;
                    p.iso = 0.3;
                    const std::string what = fmt::format(
                        "{} {} {} {} {}", toString(k.interp), k.nch, sampleTypeName(type),
                        modeName(mode), proj == view::Projection::Perspective ? "persp" : "ortho");
                    f(v, cs, tf, m, p, what);
                }
        }
}

/// Pixels whose colour sums to more than 60 (of 3 * 255): a real picture has many.
int litPixels(const Image& img) {
    int lit = 0;
    for (size_t i = 0; i < img.rgba.size(); i += 4)
        lit += img.rgba[i] + img.rgba[i + 1] + img.rgba[i + 2] > 60;
    return lit;
}

// The tolerance between the backends (mean difference <= 2/255, PSNR >= 40 dB) for every
// colour case, jittered trilinear rays.
TEST(ChannelsAgree, CpuAndGlDrawTheSameColourPictures) {
    forEachColourCase(
        true, {SampleType::UInt8, SampleType::UInt16},
        [](const Vol& v, const ChannelSettings& cs, const TransferFunction& tf, const glm::dmat4& m,
           const RenderParams& p, const std::string& what) {
            const Image gl = drawWith(Renderer::Gl, v, cs, tf, p, m, 64, 56).toImage();
            const Image cpu = drawWith(Renderer::Cpu, v, cs, tf, p, m, 64, 56).toImage();
            EXPECT_LE(meanDiff(gl, cpu), 2.0) << what;
            EXPECT_GE(psnr(gl, cpu), 40.0) << what;
            std::printf("%s: mean diff %.3f/255, PSNR %.1f dB\n", what.c_str(), meanDiff(gl, cpu),
                        psnr(gl, cpu));
            EXPECT_GT(litPixels(cpu), 150) << what;
        });
}

// GL slicing samples the same planes as the ray casters (no jitter: the slicer has none), so
// composite and MIP pictures differ only by blending order and float rounding: the grey
// slice-vs-raycast tolerance (3/255 per channel, PSNR above 45 dB) against GL ray casting, 4/255
// where six channels' pictures are summed (each march rounds on its own), and the backends'
// (mean <= 2/255, PSNR >= 40 dB) against the CPU ray caster. Iso: the slicer shows the first
// plane at or above the threshold where the ray casters refine the crossing between two planes,
// so it is held to the backends' tolerance against both. uint8 (uint16 takes the same shader
// path, only the texture format differs).
TEST(ChannelsAgree, GlSlicingDrawsTheRayCastersColourPictures) {
    forEachColourCase(
        false, {SampleType::UInt8},
        [](const Vol& v, const ChannelSettings& cs, const TransferFunction& tf, const glm::dmat4& m,
           const RenderParams& p, const std::string& what) {
            const Image slice =
                drawWith(Way{Renderer::Gl, Method::Slice}, v, cs, tf, p, m, 64, 56).toImage();
            const Image ray = drawWith(Renderer::Gl, v, cs, tf, p, m, 64, 56).toImage();
            const Image cpu = drawWith(Renderer::Cpu, v, cs, tf, p, m, 64, 56).toImage();
            std::printf(
                "%s: slice vs GL ray max %d mean %.3f PSNR %.1f; vs CPU mean %.3f PSNR %.1f\n",
                what.c_str(), maxDiff(slice, ray), meanDiff(slice, ray), psnr(slice, ray),
                meanDiff(slice, cpu), psnr(slice, cpu));
            if (p.mode != Mode::Iso) {
                EXPECT_LE(maxDiff(slice, ray), cs.channels.size() > 3 ? 4 : 3) << what;
                EXPECT_GT(psnr(slice, ray), 45.0) << what;
            } else {
                EXPECT_LE(meanDiff(slice, ray), 2.0) << what;
                EXPECT_GE(psnr(slice, ray), 40.0) << what;
            }
            EXPECT_LE(meanDiff(slice, cpu), 2.0) << what;
            EXPECT_GE(psnr(slice, cpu), 40.0) << what;
            EXPECT_GT(litPixels(slice), 150) << what;
        });
}

// GL ray casting leaps the cells the empty-space map calls empty for the channel settings (A
// through its window for rgba, the luminance through the TF for rgb, the drawn channels' tables
// for multichannel), and that changes no pixel by more than 1/255: every colour case that leaps
// (composite and iso; MIP leaps nothing), with the volume's own map against none.
TEST(ChannelsSkipping, GlLeapingTheTrueMapChangesNoPixel) {
    forEachColourCase(
        false, {SampleType::UInt8, SampleType::UInt16},
        [](const Vol& v, const ChannelSettings& cs, const TransferFunction& tf, const glm::dmat4& m,
           const RenderParams& p, const std::string& what) {
            if (p.mode == Mode::Mip) return;
            const Image without = drawWith(Renderer::Gl, v, cs, tf, p, m, 64, 56).toImage();
            const Image with =
                drawWith(Renderer::Gl, v, cs, tf, p, m, 64, 56, MapKind::True).toImage();
            EXPECT_LE(maxDiff(with, without), 1) << what;
            EXPECT_GT(litPixels(with), 150) << what;
        });
}

// The leaping is real: a map that calls every cell [0, 0] hides the red cube of an rgba volume
// from GL ray casting (A = 0 is transparent through the window), and the same map with the
// cube's channel hidden and a second, bright channel drawn hides that one too; the slicer and
// MIP, which leap nothing, still draw the cube.
TEST(ChannelsSkipping, GlLeapsWhatTheMapCallsEmpty) {
    const Vec3i dims{32, 32, 32};
    const Vol rgba = makeChannels(dims, 4, SampleType::UInt8, [](auto x, auto y, auto z, auto* o) {
        const bool in = inCube(x, y, z);
        o[0] = in ? 255 : 0, o[1] = 0, o[2] = 0, o[3] = in ? 3 : 0;
    });
    auto sum = [](const FloatImage& img) {
        double t = 0;
        for (float f : img.rgba) t += f;
        return t;
    };
    const auto cs = colourSettings(Interpretation::Rgba);
    const auto gray = TransferFunction::preset("gray");
    RenderParams p = nearestFaceOn();
    EXPECT_GT(sum(drawWith(Renderer::Gl, rgba, cs, gray, p, faceOn(), 32, 32)), 10.0);
    EXPECT_EQ(sum(drawWith(Renderer::Gl, rgba, cs, gray, p, faceOn(), 32, 32, MapKind::AllZero)),
              0.0);
    EXPECT_GT(sum(drawWith(Way{Renderer::Gl, Method::Slice}, rgba, cs, gray, p, faceOn(), 32, 32,
                           MapKind::AllZero)),
              10.0);
    p.mode = Mode::Mip;  // the cube's colour times A = 3/255 on its 256 pixels: 6.0
    EXPECT_NEAR(sum(drawWith(Renderer::Gl, rgba, cs, gray, p, faceOn(), 32, 32, MapKind::AllZero)),
                256 * 2 * 3.0 / 255, 0.01);

    const Vol two = makeChannels(dims, 2, SampleType::UInt8, [](auto x, auto y, auto z, auto* o) {
        o[0] = inCube(x, y, z) ? 255 : 0, o[1] = 255;
    });
    ChannelSettings mc;
    mc.interpretation = Interpretation::Multichannel;
    mc.channels = {style("cube", {1, 0, 0}, channelRamp({1, 0, 0})),
                   style("all", {0, 1, 0}, channelRamp({0, 1, 0}))};
    for (auto& ch : mc.channels) ch.tf.scaleOpacity(0.05);
    mc.channels[0].visible = false;
    const RenderParams q = nearestFaceOn();
    const auto shown = drawWith(Renderer::Gl, two, mc, {}, q, faceOn(), 32, 32, MapKind::True);
    EXPECT_GT(sum(shown), 10.0);
    EXPECT_EQ(sum(drawWith(Renderer::Gl, two, mc, {}, q, faceOn(), 32, 32, MapKind::AllZero)), 0.0);
    EXPECT_LE(maxAbsDiff(shown, drawWith(Renderer::Gl, two, mc, {}, q, faceOn(), 32, 32)), 1e-6);
}

/// Opaque from LUT entry 500 up (rising) or up to it (falling), over the stored values
/// [0, 1023]: stored value v sits on entry v.
TransferFunction stepTf(bool rising) {
    const double e = 500.0 / 1023, h = 0.5 / 1023;
    const float lo = rising ? 0 : 0.5f, hi = rising ? 0.5f : 0;
    TransferFunction tf("step", {{0.0, 1, 1, 1, lo},
                                 {e + (rising ? -h : h), 1, 1, 1, lo},
                                 {e + (rising ? h / 2 : 1.5 * h), 1, 1, 1, hi},
                                 {1.0, 1, 1, 1, hi}});
    tf.setWindow(0, 1023);
    return tf;
}

// Both backends leap by render's ColourCells. For cells whose every channel holds one value r,
// the cells ColourCells calls empty (on the bounds where a sample reads the table entry beside
// its own value, and where a hidden channel is bright) are the ones each backend leaps: GL given
// a map whose cells range over [r, r] over a volume it would draw (nothing drawn where leapt),
// the CPU ray caster drawing a volume of r everywhere from its own cells (no sample taken where
// leapt). The rising and falling edges were classified differently by the two before.
TEST(ChannelsSkipping, BothBackendsLeapTheCellsColourCellsCallsEmpty) {
    struct Case {
        std::string what;
        ChannelSettings cs;
        TransferFunction tf;
        uint16_t r;      ///< every channel's value in every cell
        uint16_t shown;  ///< every channel's value of the volume GL draws (visible)
        bool visible;    ///< what ColourCells says, worked out by hand
    };
    const TransferFunction up = stepTf(true), down = stepTf(false);
    ChannelSettings rgb = colourSettings(Interpretation::Rgb, 65535);
    ChannelSettings rgba = colourSettings(Interpretation::Rgba, 65535);
    rgba.window = {10, 65535};
    ChannelSettings mc;
    mc.interpretation = Interpretation::Multichannel;
    mc.channels = {style("hidden", {1, 0, 0}, channelRamp({1, 0, 0})),
                   style("drawn", {0, 1, 0}, up)};
    mc.channels[0].tf.setWindow(0, 100);  // would be visible at every r below if drawn
    mc.channels[0].visible = false;
    const std::vector<Case> cases{
        {"rgb falling at its edge", rgb, down, 500, 0, true},
        {"rgb falling one above", rgb, down, 501, 0, true},  // reads entry 500 beside 501
        {"rgb falling two above", rgb, down, 502, 0, false},
        {"rgb rising one below", rgb, up, 499, 2000, true},  // reads entry 500 beside 499
        {"rgb rising two below", rgb, up, 498, 2000, false},
        {"rgba A at the window", rgba, up, 10, 65535, true},
        {"rgba A below the window", rgba, up, 9, 65535, false},
        {"multichannel rising one below", mc, {}, 499, 2000, true},
        {"multichannel rising two below", mc, {}, 498, 2000, false},
    };
    const Vec3i dims{16, 16, 16};
    RenderParams p;  // composite, trilinear (the CPU's SIMD loop: the one that leaps), leaping
    const glm::dmat4 m = faceOn();
    const auto alphaSum = [](const FloatImage& img) {
        double t = 0;
        for (size_t i = 3; i < img.rgba.size(); i += 4) t += img.rgba[i];
        return t;
    };
    for (const Case& k : cases) {
        const int nch = k.cs.interpretation == Interpretation::Rgb    ? 3
                        : k.cs.interpretation == Interpretation::Rgba ? 4
                                                                      : 2;
        const auto fill = [&](uint16_t value) {
            return makeChannels(dims, nch, SampleType::UInt16, [&](auto, auto, auto, auto* o) {
                for (int c = 0; c < nch; ++c) o[c] = value;
            });
        };
        // The classification as the draw's sampling plans give it.
        const VolumeInfo info{dims, glm::dvec3(1.0), SampleType::UInt16, {0, 65535}, nch};
        const LevelPlacement level = placeLevel(SampleType::UInt16, 0, {{0, 0, 0}, dims}, dims);
        std::vector<ColourCells::Drawn> drawn;
        const auto plan = [&](const TransferFunction& tf, int ch) {
            drawn.push_back(ColourCells::drawnOf(planSampling(info, tf, level, m, p, 16, 16),
                                                 SampleType::UInt16, tf, ch));
        };
        if (nch == 2)
            plan(k.cs.channels[1].tf, 1);
        else
            plan(k.tf, 0);
        const ColourCells cells(k.cs, p.mode, drawn);
        const std::vector<uint32_t> range(size_t(nch), k.r);
        EXPECT_EQ(cells(range.data(), range.data()), k.visible) << k.what;

        auto esm = std::make_shared<EmptySpaceMap>(dims, Vec3i{8, 8, 8}, nch);
        for (int64_t z = 0; z < 2; ++z)
            for (int64_t y = 0; y < 2; ++y)
                for (int64_t x = 0; x < 2; ++x)
                    for (int c = 0; c < nch; ++c) esm->setRange({x, y, z}, k.r, k.r, c);
        const Vol shown = fill(k.shown);
        EXPECT_GT(alphaSum(drawWith(Renderer::Gl, shown, k.cs, k.tf, p, m, 16, 16)), 1.0) << k.what;
        EXPECT_EQ(alphaSum(drawWith(Renderer::Gl, shown, k.cs, k.tf, p, m, 16, 16, esm)) > 0,
                  k.visible)
            << k.what;

        const Vol uniform = fill(k.r);
        CpuRayCaster caster(info);
        caster.setTransferFunction(k.tf);
        caster.setChannels(k.cs);
        FloatImage img{16, 16, std::vector<float>(16 * 16 * 4, 0.0f)};
        caster.render(level, uniform.samples, m, p, img);
        EXPECT_EQ(caster.lastSampleCount() > 0, k.visible)
            << k.what << ": " << caster.lastSampleCount() << " samples";
    }
}

// The checks of setChannels, on each backend (the method does not matter).
TEST(ChannelsAgree, SetChannelsRefusesWhatDoesNotFitTheVolume) {
    for (Renderer r : {Renderer::Cpu, Renderer::Gl}) {
        VolumeInfo info{{8, 8, 8}, glm::dvec3(1.0), SampleType::UInt8, {0, 255}, 3};
        TileBackend* b = backend(r, info);
        EXPECT_THROW(b->setChannels(colourSettings(Interpretation::Rgba)), ValueError);
        EXPECT_THROW(b->setChannels(ChannelSettings{}), ValueError);  // grey for 3 channels
        auto bad = colourSettings(Interpretation::Rgb);
        bad.window = {10, 10};
        EXPECT_THROW(b->setChannels(bad), ValueError);
        b->setChannels(colourSettings(Interpretation::Rgb));
        EXPECT_EQ(b->channels().interpretation, Interpretation::Rgb);

        // A 3-channel volume drawn before setChannels (grey) is refused, not drawn as channel 0.
        const Vol v = makeChannels({5, 5, 5}, 3, SampleType::UInt8,
                                   [](auto, auto, auto, auto* o) { o[0] = o[1] = o[2] = 100; });
        VolumeInfo vi{v.dims, glm::dvec3(1.0), v.type, {0, 255}, 3};
        TileBackend* b3 = backend(r, vi);  // a fresh one: no other test draws 5^3
        auto tv = b3->upload(LevelData{0, {{0, 0, 0}, v.dims}, v.type, 3, v.samples});
        b3->begin(8, 8);
        EXPECT_THROW(b3->draw(*tv, faceOn(), RenderParams{}), ValueError);
        b3->setChannels(colourSettings(Interpretation::Rgb));
        b3->draw(*tv, faceOn(), RenderParams{});
        EXPECT_GT(b3->read().at(4, 4)[3], 0.0f);

        info.channels = 17;
        TileBackend* b17 = backend(r, info);
        ChannelSettings many;
        many.interpretation = Interpretation::Multichannel;
        many.channels.assign(17, style("c", {1, 1, 1}, channelRamp({1, 1, 1})));
        try {
            b17->setChannels(many);
            ADD_FAILURE() << "17 channels accepted";
        } catch (const ValueError& e) {
            EXPECT_NE(std::string(e.what()).find("at most 16"), std::string::npos) << e.what();
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Ways, Channels,
                         ::testing::Values(Way{Renderer::Cpu}, Way{Renderer::Gl},
                                           Way{Renderer::Gl, Method::Slice}),
                         [](const auto& i) {
                             return i.param.renderer == Renderer::Cpu ? std::string("cpu")
                                    : i.param.method == Method::Slice ? std::string("gl_slice")
                                                                      : std::string("gl");
                         });

}  // namespace
}  // namespace voxwall::render::test
