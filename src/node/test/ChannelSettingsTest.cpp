// ChannelSettingsTest.cpp — how a store's channels are shown by default: the
// manifest's interpretation, names and colours, percentile windows of the fallback, rgb windows,
// the frame's visible mask and blend, per-channel windows; and the node engine's one check.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "voxwall/core/Error.h"
#include "voxwall/io/MemoryReader.h"
#include "voxwall/node/LevelVolumes.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/store/Converter.h"
#include "voxwall/test/TestData.h"

using namespace voxwall;
using namespace voxwall::node;

namespace {

// A C-channel store: channel c of voxel i is (c + 1) * 10 inside a centred cube, 0 outside.
std::filesystem::path channelStore(const test::TempDir& dir, io::Interpretation in, int nch,
                                   SampleType t = SampleType::UInt8) {
    const Vec3i d{24, 20, 16};
    const size_t sb = sampleBytes(t);
    std::vector<std::byte> data(size_t(d.product()) * size_t(nch) * sb);
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x) {
                const bool inside = x >= 6 && x < 18 && y >= 5 && y < 15 && z >= 4 && z < 12;
                for (int c = 0; c < nch; ++c) {
                    const size_t i = (size_t((z * d.y + y) * d.x + x) * size_t(nch) + size_t(c));
                    const uint16_t v = inside ? uint16_t((c + 1) * 10) : 0;
                    std::memcpy(&data[i * sb], &v, sb);  // little-endian: low byte first
                }
            }
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = t;
    info.format = "memory";
    info.interpretation = in;
    info.channels = io::defaultChannels(nch, in);
    if (in == io::Interpretation::Multichannel) {
        info.channels[0] = {"dapi", {0, 255, 0}};
        info.channels[1] = {"gfp", {255, 0, 255}};
    }
    io::MemoryReader reader(info, std::move(data));
    store::ConvertOptions o;
    o.depth = 1;
    o.levels = 2;
    o.quiet = true;
    const auto out = dir.path / "c.store";
    store::convertVolume(reader, out, o);
    return out;
}

}  // namespace

TEST(ChannelSettings, MultichannelDefaultsComeFromTheManifestAndTheFallback) {
    test::TempDir dir;
    store::VolumeStore s(channelStore(dir, io::Interpretation::Multichannel, 2));
    const auto& m = s.manifest();
    EXPECT_EQ(volumeInfo(m).channels, 2);
    EXPECT_EQ(levelData(s.readLevel(1)).channels, 2);
    // The cube is 10 in channel 0 and 20 in channel 1 everywhere it is non-zero: the
    // percentiles coincide, so the window is [0, value].
    const auto pct = channelPercentiles(s.readLevel(0), 0.005, 0.995);
    ASSERT_EQ(pct.size(), 2u);
    EXPECT_EQ(pct[0], (std::array<double, 2>{0, 10}));
    EXPECT_EQ(pct[1], (std::array<double, 2>{0, 20}));

    ChannelView view;
    view.visible = 0b10;
    view.blend = render::ChannelBlend::Max;
    const auto cs = channelSettings(m, pct, view, {{1, 5, 50}});
    EXPECT_EQ(cs.interpretation, render::Interpretation::Multichannel);
    EXPECT_EQ(cs.blend, render::ChannelBlend::Max);
    ASSERT_EQ(cs.channels.size(), 2u);
    EXPECT_EQ(cs.channels[0].name, "dapi");
    EXPECT_EQ(cs.channels[0].colour, (std::array<float, 3>{0, 1, 0}));
    EXPECT_EQ(cs.channels[1].colour, (std::array<float, 3>{1, 0, 1}));
    EXPECT_FALSE(cs.channels[0].visible);
    EXPECT_TRUE(cs.channels[1].visible);
    EXPECT_EQ(cs.channels[0].tf.window(), (std::array<double, 2>{0, 10}));
    EXPECT_EQ(cs.channels[1].tf.window(), (std::array<double, 2>{5, 50}));  // the override
    // The ramp: black and transparent at the window's bottom, the colour opaque at its top.
    EXPECT_EQ(cs.channels[1].tf.lut().back(), (std::array<float, 4>{1, 0, 1, 1}));
    EXPECT_EQ(cs.channels[1].tf.lut().front(), (std::array<float, 4>{0, 0, 0, 0}));

    const auto all = shownAs(cs, ChannelView{});
    EXPECT_TRUE(all.channels[0].visible && all.channels[1].visible);
    EXPECT_EQ(all.blend, render::ChannelBlend::Additive);
    // No fallback windows: the stored range.
    EXPECT_EQ(channelSettings(m, {}, {}, {}).channels[0].tf.window(),
              (std::array<double, 2>{0, 20}));
}

TEST(ChannelSettings, PercentilesIgnoreTheZeroBackground) {
    store::LevelVolume v;
    v.box = {{0, 0, 0}, {1000, 1, 2}};
    v.channels = 1;
    v.sampleType = SampleType::UInt16;
    v.data.resize(2000 * 2);
    for (uint16_t i = 0; i < 1000; ++i) std::memcpy(&v.data[2 * i], &i, 2);  // 0..999, then 0s
    const auto p = channelPercentiles(v, 0.005, 0.995);
    ASSERT_EQ(p.size(), 1u);
    // 999 non-zero samples 1..999: the 0.5 % point is 5, the 99.5 % point 995.
    EXPECT_EQ(p[0], (std::array<double, 2>{5, 995}));
    std::fill(v.data.begin(), v.data.end(), std::byte{0});
    EXPECT_EQ(channelPercentiles(v, 0.005, 0.995)[0], (std::array<double, 2>{0, 1}));
}

TEST(ChannelSettings, RgbWindowIsTheSampleRangeForEightBits) {
    test::TempDir dir;
    const store::Manifest m = store::Manifest::load(channelStore(dir, io::Interpretation::Rgb, 3));
    const auto cs = channelSettings(m, {}, {}, {});
    EXPECT_EQ(cs.interpretation, render::Interpretation::Rgb);
    EXPECT_EQ(cs.window, (std::array<double, 2>{0, 255}));
    EXPECT_TRUE(cs.channels.empty());
    // A grey store: Grey, as before.
    test::TempDir g;
    const auto grey = store::Manifest::load(test::syntheticStore(g, {16, 16, 16}, 1, 1));
    EXPECT_EQ(channelSettings(grey, {}, {}, {}).interpretation, render::Interpretation::Grey);
}

// The node engine is where render, view and mpirun open the store for drawing: the channel
// settings reach the backend there (and with each frame that changes them), on either backend
// and with either GL method.
TEST(ChannelSettings, TheNodeEngineAppliesTheChannelsAndChecksThemOnce) {
    test::TempDir dir;
    const auto path = channelStore(dir, io::Interpretation::Multichannel, 2);
    store::VolumeStore s(path);
    Job job;
    NodeConfig config;
    job.wall = test::gridWall(1, 1, 32, 32, 1);
    config.tiles = {0};
    config.renderer = render::Renderer::Cpu;
    job.channels.visible = 0b01;
    render::Image cpuBoth;
    {
        NodeRenderer node(s, job, config);
        FrameState st;
        st.waitForLoads = true;
        const auto one = node.renderFrame(st);
        ASSERT_EQ(one.size(), 1u);
        st.channels = ChannelView{0b11, 1, render::ChannelBlend::Max};
        const auto two = node.renderFrame(st);
        EXPECT_EQ(node.job().channels, *st.channels);
        // Channel 1 (magenta) came on: the picture changed, and gained red.
        int redOne = 0, redTwo = 0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                redOne += one[0].image.at(x, y)[0];
                redTwo += two[0].image.at(x, y)[0];
            }
        EXPECT_EQ(redOne, 0);
        EXPECT_GT(redTwo, 0);
        cpuBoth = two[0].image;
    }
    // The GL slicer draws the same frame (the backends' tolerance: mean difference <= 2/255).
    setenv("LP_NUM_THREADS", "1", 0);
    config.renderer = render::Renderer::Gl;
    job.params.method = render::Method::Slice;
    NodeRenderer node(s, job, config);
    FrameState st;
    st.waitForLoads = true;
    st.channels = ChannelView{0b11, 1, render::ChannelBlend::Max};
    const auto sliced = node.renderFrame(st);
    ASSERT_EQ(sliced.size(), 1u);
    const auto& img = sliced[0].image;
    ASSERT_EQ(img.rgba.size(), cpuBoth.rgba.size());
    double diff = 0;
    int red = 0;
    for (size_t i = 0; i < img.rgba.size(); ++i) {
        diff += std::abs(int(img.rgba[i]) - int(cpuBoth.rgba[i]));
        red += i % 4 == 0 ? img.rgba[i] : 0;
    }
    EXPECT_LE(diff / double(img.rgba.size()), 2.0);
    EXPECT_GT(red, 0);
}
