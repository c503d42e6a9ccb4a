// CpuColourTest.cpp — the colour ray caster's Highway loop against its scalar loop (the
// reference) on every compiled target: rgb, rgba and 2 / 3 / 6 / 16 channels, uint8 and uint16,
// every mode, both projections, with and without empty-space skipping; and what skipping costs
// when a channel is hidden, counted in samples.
#include <cmath>
#include <cstring>

#include <hwy/targets.h>

#include "../CpuRayCasterKernel.h"

#include "voxwall/render/cpu/CellMap.h"
#include "voxwall/render/cpu/CpuRayCaster.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::render::test {
namespace {

/// Channel c of voxel (x, y, z) in [0, 1]: a cone falling from a centre of its own to 0 at a
/// distance of 0.32 of the volume (zero beyond it: empty space for every TF below).
double cone(Vec3i d, int c, int64_t x, int64_t y, int64_t z) {
    const double cx = 0.3 + 0.4 * std::fmod(0.37 * c, 1.0),
                 cy = 0.3 + 0.4 * std::fmod(0.61 * c, 1.0),
                 cz = 0.3 + 0.4 * std::fmod(0.23 * c + 0.5, 1.0);
    const double px = (x + 0.5) / double(d.x) - cx, py = (y + 0.5) / double(d.y) - cy,
                 pz = (z + 0.5) / double(d.z) - cz;
    return std::max(0.0, 1.0 - std::sqrt(px * px + py * py + pz * pz) / 0.32);
}

/// C interleaved channels of cones (uint16: a little noise below 1/255 of the range on top).
std::vector<std::byte> coneChannels(Vec3i d, int nch, SampleType type) {
    const size_t sb = sampleBytes(type);
    std::vector<std::byte> out(size_t(d.product()) * size_t(nch) * sb);
    const double vmax = sampleMax(type);
    size_t i = 0;
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x)
                for (int c = 0; c < nch; ++c, ++i) {
                    const double v = cone(d, c, x, y, z);
                    if (sb == 1) {
                        out[i] = std::byte(uint8_t(std::lround(v * vmax)));
                    } else {
                        const uint16_t s =
                            uint16_t(std::lround(v * (vmax - 8)) + (v > 0 ? i % 7 : 0));
                        std::memcpy(&out[i * 2], &s, 2);
                    }
                }
    return out;
}

ChannelSettings settingsFor(int nch, SampleType type) {
    const double vmax = sampleMax(type);
    ChannelSettings cs;
    cs.window = {0, vmax};
    if (nch == 3) {
        cs.interpretation = Interpretation::Rgb;
    } else if (nch == 4) {
        cs.interpretation = Interpretation::Rgba;
    } else {
        cs.interpretation = Interpretation::Multichannel;
        for (int c = 0; c < nch; ++c) {
            ChannelStyle s;
            s.colour = {float(c % 3 == 0), float(c % 3 == 1), float(c % 3 == 2 || c > 5)};
            s.tf = channelRamp(s.colour);
            s.tf.setWindow(0.15 * vmax, vmax);  // transparent below: cells to leap
            s.visible = c != 1 || nch != 3;     // one hidden channel among 3
            cs.channels.push_back(s);
        }
        cs.blend = nch == 6 ? ChannelBlend::Max : ChannelBlend::Additive;
    }
    return cs;
}

RenderParams colourParams(Mode mode, bool skip) {
    RenderParams p;
    p.method = Method::Raycast;
    p.mode = mode;
    p.jitter = true;
    p.iso = 0.45;
    p.emptySpaceSkipping = skip;
    return p;
}

/// The test's view, turned (or along z where `turned` is false: rays that stay in a cell or
/// step to the next plane of voxels, where the loops reuse what a lane read for its last sample).
glm::dmat4 view(view::Projection proj, int w, int h, bool turned = true) {
    view::ViewParams v;
    if (turned) v.rotateDeg = {25, -40, 15};
    v.projection = proj;
    return view::tileView(gridWall(1, 1, w, h), v, {1, 1, 1}, 0, 0).objectToClip;
}

struct Drawn {
    Image image;
    uint64_t samples;
};

Drawn draw(const std::vector<std::byte>& vol, Vec3i dims, SampleType type,
           const ChannelSettings& cs, int nch, const RenderParams& p, const glm::dmat4& m,
           bool simd, int w, int h, const TransferFunction& tf = TransferFunction::preset("hot")) {
    VolumeInfo info{dims, glm::dvec3(1.0), type, {0, double(sampleMax(type))}, nch};
    CpuRayCaster caster(info);
    caster.setTransferFunction(tf);
    caster.setChannels(cs);
    caster.setSimd(simd);
    FloatImage img{w, h, std::vector<float>(size_t(w) * size_t(h) * 4, 0.0f)};
    caster.render(placeLevel(type, 0, {{0, 0, 0}, dims}, dims), vol, m, p, img);
    return {img.toImage(), caster.lastSampleCount()};
}

// The Highway colour loop draws the scalar colour loop's picture within 1/255 on every target
// this build has and this CPU runs, with and without leaping (the scalar loop never leaps, so
// skipping is checked against the picture without it too).
TEST(CpuColour, SimdLoopMatchesTheScalarLoopOnEveryTarget) {
    const Vec3i dims{22, 19, 24};
    const int w = 34, h = 30;
    const auto targets = hwy::SupportedAndGeneratedTargets();
    ASSERT_FALSE(targets.empty());
    int compared = 0;
    for (int nch : {3, 4, 2, 6, 16})
        for (SampleType type : {SampleType::UInt8, SampleType::UInt16}) {
            const auto vol = coneChannels(dims, nch, type);
            const ChannelSettings cs = settingsFor(nch, type);
            for (int v = 0; v < 3; ++v)
                for (Mode mode : {Mode::Composite, Mode::Mip, Mode::Iso}) {
                    const auto proj =
                        v == 1 ? view::Projection::Perspective : view::Projection::Orthographic;
                    const auto m = view(proj, w, h, v < 2);
                    const Drawn scalar =
                        draw(vol, dims, type, cs, nch, colourParams(mode, false), m, false, w, h);
                    int lit = 0;
                    for (size_t i = 3; i < scalar.image.rgba.size(); i += 4)
                        lit += scalar.image.rgba[i] > 20;
                    EXPECT_GT(lit, 40) << nch << " " << modeName(mode);  // a real picture
                    for (int64_t target : targets) {
                        hwy::SetSupportedTargetsForTest(target);
                        for (bool skip : {false, true}) {
                            const Drawn simd = draw(vol, dims, type, cs, nch,
                                                    colourParams(mode, skip), m, true, w, h);
                            EXPECT_LE(maxDiff(scalar.image, simd.image), 1)
                                << hwy::TargetName(target) << " C " << nch << " "
                                << sampleTypeName(type) << " " << modeName(mode) << " view " << v
                                << " skip " << skip;
                            if (!skip && mode == Mode::Mip) {
                                EXPECT_EQ(simd.samples, scalar.samples);  // every sample taken
                            }
                            ++compared;
                        }
                    }
                    hwy::SetSupportedTargetsForTest(0);
                }
        }
    EXPECT_GE(compared, 5 * 2 * 3 * 3 * 2);
}

// Multichannel passes read alpha and colour with one gather where the frame's colour error
// budget allows: a colour per half LUT entry (off from the lerp by a quarter of a neighbour step
// plus rounding, summed over additive passes), or, where a LUT's colours are one hue, the hue
// times a 16-bit shade per entry. TFs whose colours climb from 0 to 1 over 0.3 of the window
// (0.83/255 an entry): of a turning hue (magenta to white), two passes stay in the budget (the
// half-entry tables at about 0.66/255 of their 0.75/255), three do not (the alpha and colour
// tables); of one hue (red, green, blue in turn), every pass takes the hue table. All within
// 1/255 of the scalar loop on every target.
TEST(CpuColour, SteepChannelColoursStayWithinOneStep) {
    const Vec3i dims{22, 19, 24};
    const int w = 34, h = 30;
    for (bool oneHue : {false, true})
        for (int nch : {2, 3}) {
            const auto vol = coneChannels(dims, nch, SampleType::UInt16);
            ChannelSettings cs = settingsFor(nch, SampleType::UInt16);
            for (size_t c = 0; c < cs.channels.size(); ++c) {
                const float r = !oneHue || c % 3 == 0, g = oneHue && c % 3 == 1,
                            b = !oneHue || c % 3 == 2;
                cs.channels[c].tf =
                    TransferFunction("steep", {{0.0, 0, 0, 0, 0},
                                               {0.35, 0, 0, 0, 0.2},
                                               {0.65, r, oneHue ? g : 0.4f, b, 0.5},
                                               {1.0, r, oneHue ? g : 1.0f, b, 0.9}});
                cs.channels[c].tf.setWindow(0, sampleMax(SampleType::UInt16));
                cs.channels[c].visible = true;
            }
            for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective}) {
                const auto m = view(proj, w, h);
                const RenderParams p = colourParams(Mode::Composite, true);
                const Drawn scalar =
                    draw(vol, dims, SampleType::UInt16, cs, nch, p, m, false, w, h);
                int lit = 0;
                for (size_t i = 3; i < scalar.image.rgba.size(); i += 4)
                    lit += scalar.image.rgba[i] > 20;
                EXPECT_GT(lit, 40) << nch;
                for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
                    hwy::SetSupportedTargetsForTest(target);
                    const Drawn simd =
                        draw(vol, dims, SampleType::UInt16, cs, nch, p, m, true, w, h);
                    EXPECT_LE(maxDiff(scalar.image, simd.image), 1)
                        << hwy::TargetName(target) << " C " << nch << " " << int(proj)
                        << " one hue " << oneHue;
                }
                hwy::SetSupportedTargetsForTest(0);
            }
        }
}

// packAlphaShade: a LUT of one hue (a channel's own colour ramp: red, magenta) packs into its
// hue and a shade per entry, off by the 16-bit rounding at most, the entry's fp16 alpha beside
// it; a LUT whose hue turns (the mri preset: brown to white) is far from any one hue (the loop
// reads its other tables); colourless entries pack to shade 0.
TEST(CpuColour, OneHueLutsPackIntoHueAndShade) {
    for (const std::array<float, 3> colour :
         {std::array<float, 3>{1, 0, 0}, std::array<float, 3>{1, 0, 1}}) {
        const TransferFunction tf = channelRamp(colour);
        const auto& lut = tf.lut();
        std::array<float, 3> hue{};
        std::vector<uint32_t> words;
        const float bound = cpu::packAlphaShade(lut.data(), hue, words);
        EXPECT_LE(bound, 0.5f / 65535.0f + 1e-6f);
        for (int ch = 0; ch < 3; ++ch) EXPECT_FLOAT_EQ(hue[size_t(ch)], colour[size_t(ch)]);
        ASSERT_EQ(words.size(), size_t(cpu::kLut));
        for (size_t i = 0; i < words.size(); i += 97) {
            EXPECT_EQ(words[i] & 0xffffu, cpu::halfOf(lut[i][3])) << i;
            EXPECT_NEAR(float(words[i] >> 16) / 65535.0f, lut[i][0], 0.5f / 65535.0f) << i;
        }
    }
    std::array<float, 3> hue{};
    std::vector<uint32_t> words;
    EXPECT_GT(cpu::packAlphaShade(TransferFunction::preset("mri").lut().data(), hue, words), 0.05f);
    const TransferFunction dark("dark", {{0.0, 0, 0, 0, 0}, {1.0, 0, 0, 0, 1}});
    EXPECT_EQ(cpu::packAlphaShade(dark.lut().data(), hue, words), 0.0f);
    EXPECT_EQ(words.back(), uint32_t(cpu::halfOf(1.0f)));
}

// Additive channels clamp their sum to 1, so a ray whose passes sum to 1 in every component
// is drawn whatever it adds: the lane loop ends it there. Three faint white channels over
// overlapping cones fill up and take fewer samples than the scalar loop (which marches every pass
// until it is opaque) for the same picture; pure red, green and blue channels cannot sum past 1 in
// any colour (the frame does not look) and take the scalar loop's samples.
TEST(CpuColour, AdditiveChannelsEndOnceTheirSumIsFull) {
    const Vec3i dims{40, 36, 44};
    const int w = 48, h = 40;
    const auto vol = coneChannels(dims, 3, SampleType::UInt8);
    for (bool white : {true, false}) {
        ChannelSettings cs;
        cs.interpretation = Interpretation::Multichannel;
        cs.window = {0, 255};
        cs.blend = ChannelBlend::Additive;
        for (size_t c = 0; c < 3; ++c) {
            ChannelStyle& s = cs.channels.emplace_back();
            s.colour = white ? std::array<float, 3>{1, 1, 1}
                             : std::array<float, 3>{float(c == 0), float(c == 1), float(c == 2)};
            const auto [r, g, b] = s.colour;
            s.tf = TransferFunction("faint", {{0.0, r, g, b, 0}, {1.0, r, g, b, 0.1}});
            s.tf.setWindow(0.15 * 255, 255);
            s.visible = true;
        }
        for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective}) {
            const auto m = view(proj, w, h);
            const RenderParams p = colourParams(Mode::Composite, false);
            const Drawn scalar = draw(vol, dims, SampleType::UInt8, cs, 3, p, m, false, w, h);
            EXPECT_GT(scalar.samples, 10000u);
            int full = 0;  // white pixels: sums that reached 1
            for (size_t i = 0; i < scalar.image.rgba.size(); i += 4)
                full += scalar.image.rgba[i] == 255 && scalar.image.rgba[i + 2] == 255 &&
                        scalar.image.rgba[i + 3] == 255;
            EXPECT_EQ(full > 200, white) << full;
            for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
                hwy::SetSupportedTargetsForTest(target);
                const Drawn simd = draw(vol, dims, SampleType::UInt8, cs, 3, p, m, true, w, h);
                const std::string what =
                    fmt::format("{} {} {}", hwy::TargetName(target), white, int(proj));
                EXPECT_LE(maxDiff(scalar.image, simd.image), 1) << what;
                const double share = double(simd.samples) / double(scalar.samples);
                if (white)
                    EXPECT_LT(share, 0.92) << what;
                else  // (the loops' termination rounds apart on a few samples)
                    EXPECT_NEAR(share, 1.0, 1e-4) << what;
            }
            hwy::SetSupportedTargetsForTest(0);
        }
    }
}

// Leaping takes fewer samples where the TF leaves space empty (the cones' outside), and the
// three-channel case with nearest sampling (the scalar loop) is drawn too.
TEST(CpuColour, SkippingTakesFewerSamplesInEveryInterpretation) {
    const Vec3i dims{40, 40, 40};
    for (int nch : {3, 4, 2}) {
        const auto vol = coneChannels(dims, nch, SampleType::UInt8);
        ChannelSettings cs = settingsFor(nch, SampleType::UInt8);
        // rgb: luminance below a fifth of the range is transparent
        const TransferFunction tf("step",
                                  {{0.0, 1, 1, 1, 0}, {0.2, 1, 1, 1, 0}, {1.0, 1, 0.5, 0, 0.6}});
        const auto m = view(view::Projection::Perspective, 48, 48);
        const Drawn all = draw(vol, dims, SampleType::UInt8, cs, nch,
                               colourParams(Mode::Composite, false), m, true, 48, 48, tf);
        const Drawn leapt = draw(vol, dims, SampleType::UInt8, cs, nch,
                                 colourParams(Mode::Composite, true), m, true, 48, 48, tf);
        EXPECT_LE(maxDiff(all.image, leapt.image), 1) << nch;
        EXPECT_LT(leapt.samples * 2, all.samples) << nch;  // the cones fill a seventh of the box
    }
}

// A hidden channel costs nothing: channel 1 of 2 hidden, the frame takes no more samples than
// the single-channel store of channel 0 drawn the same way (one channel of one), and as many
// as that store drawn as grey with the same TF (the grey loop's steps round differently: within
// a thousandth), and draws the same picture.
TEST(CpuColour, AHiddenChannelCostsNothing) {
    const Vec3i dims{40, 36, 44};
    const auto two = coneChannels(dims, 2, SampleType::UInt8);
    std::vector<std::byte> first(size_t(dims.product()));
    for (size_t i = 0; i < first.size(); ++i) first[i] = two[2 * i];
    ChannelSettings cs = settingsFor(2, SampleType::UInt8);
    cs.channels[1].visible = false;
    const TransferFunction tf = cs.channels[0].tf;
    for (auto proj : {view::Projection::Orthographic, view::Projection::Perspective})
        for (Mode mode : {Mode::Composite, Mode::Iso}) {
            const auto m = view(proj, 56, 48);
            const RenderParams p = colourParams(mode, true);
            const Drawn hidden = draw(two, dims, SampleType::UInt8, cs, 2, p, m, true, 56, 48);
            const Drawn grey =
                draw(first, dims, SampleType::UInt8, ChannelSettings{}, 1, p, m, true, 56, 48, tf);
            ChannelSettings alone = cs;
            alone.channels.resize(1);
            const Drawn single = draw(first, dims, SampleType::UInt8, alone, 1, p, m, true, 56, 48);
            cs.channels[1].visible = true;
            const Drawn both = draw(two, dims, SampleType::UInt8, cs, 2, p, m, true, 56, 48);
            cs.channels[1].visible = false;
            const std::string what = fmt::format("{} {}", modeName(mode), int(proj));
            EXPECT_GT(hidden.samples, 1000u) << what;
            EXPECT_LE(hidden.samples, single.samples) << what;
            EXPECT_LE(double(hidden.samples), double(grey.samples) * 1.001) << what;
            EXPECT_EQ(hidden.image.rgba, single.image.rgba) << what;
            EXPECT_LT(hidden.samples, both.samples / 2 + both.samples / 4) << what;
            EXPECT_LE(maxDiff(hidden.image, grey.image), 2) << what;
        }
}

// A multichannel CellMap's ranges are those of each channel's own map.
TEST(CpuColour, CellMapKeepsARangePerChannel) {
    const Vec3i dims{13, 9, 11};
    const auto three = coneChannels(dims, 3, SampleType::UInt16);
    CellMap all(dims, SampleType::UInt16, three, ThreadPool::shared(), 3);
    EXPECT_EQ(all.channels(), 3);
    for (int c = 0; c < 3; ++c) {
        std::vector<std::byte> one(size_t(dims.product()) * 2);
        for (size_t i = 0; i < size_t(dims.product()); ++i)
            std::memcpy(&one[i * 2], &three[(i * 3 + size_t(c)) * 2], 2);
        const CellMap single(dims, SampleType::UInt16, one, ThreadPool::shared());
        for (int64_t z = 0; z < all.grid().z; ++z)
            for (int64_t y = 0; y < all.grid().y; ++y)
                for (int64_t x = 0; x < all.grid().x; ++x)
                    EXPECT_EQ(all.range({x, y, z}, c), single.range({x, y, z}));
    }
}

// The map turns leaping off where it finds under 1 cell in CellMap::kLeapShare (16) empty: two
// channels of 42 (visible, faint: the rays cross the box) with a corner cube of E^3 zeros.
// A cell reads its 4^3 voxels and one more along each axis, so it is empty where 4 c + 4 < E:
// E = 16 leaves 3^3 = 27 of the 10^3 cells empty (too few: the frame takes every sample the
// frame without skipping takes), E = 20 leaves 4^3 = 64 (enough: fewer samples).
TEST(CpuColour, LeapsOnlyWhereTheMapFindsEnoughToLeap) {
    const Vec3i dims{40, 40, 40};
    const int w = 48, h = 48;
    for (int edge : {16, 20}) {
        std::vector<std::byte> vol(size_t(dims.product()) * 2, std::byte{42});
        for (int64_t z = 0; z < edge; ++z)
            for (int64_t y = 0; y < edge; ++y)
                for (int64_t x = 0; x < edge; ++x)
                    for (size_t c = 0; c < 2; ++c)
                        vol[size_t((z * dims.y + y) * dims.x + x) * 2 + c] = std::byte{0};
        const ChannelSettings cs = settingsFor(2, SampleType::UInt8);
        VolumeInfo info{dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}, 2};
        CpuRayCaster caster(info);
        caster.setChannels(cs);
        CellMap cells(dims, SampleType::UInt8, vol, ThreadPool::shared(), 2);
        const auto level = placeLevel(SampleType::UInt8, 0, {{0, 0, 0}, dims}, dims);
        const auto m = view(view::Projection::Perspective, w, h);
        auto frame = [&](bool skip) {
            FloatImage img{w, h, std::vector<float>(size_t(w) * size_t(h) * 4, 0.0f)};
            caster.render(level, vol, m, colourParams(Mode::Composite, skip), img, &cells);
            return Drawn{img.toImage(), caster.lastSampleCount()};
        };
        const Drawn all = frame(false), leapt = frame(true);
        const size_t empty = size_t(std::pow((edge - 5) / 4 + 1, 3));
        EXPECT_EQ(cells.emptyCells(), empty) << edge;
        EXPECT_EQ(cells.worthLeaping(), empty * CellMap::kLeapShare >= 1000) << edge;
        EXPECT_GT(all.samples, 10000u) << edge;
        if (edge == 16) {
            EXPECT_FALSE(cells.worthLeaping());
            EXPECT_EQ(leapt.samples, all.samples);
            EXPECT_EQ(leapt.image.rgba, all.image.rgba);
        } else {
            EXPECT_TRUE(cells.worthLeaping());
            EXPECT_LT(leapt.samples, all.samples);
            EXPECT_LE(maxDiff(all.image, leapt.image), 1);
        }
    }
}

}  // namespace
}  // namespace voxwall::render::test
