// Multi-channel stores on the command line: `extract` writes every channel
// (interleaved raw, NIfTI RGB24 for uint8 rgb, 5D NIfTI otherwise) or one with --channel K, byte
// for byte; `info` lists the channels (rendering them: ChannelsRenderCliTest.cpp).
#include <gtest/gtest.h>

#include <cstring>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"
#include "voxwall/io/MemoryReader.h"
#include "voxwall/store/Converter.h"

using namespace voxwall;
using namespace voxwall::test;

namespace {

constexpr int kX = 21, kY = 13, kZ = 9;  // odd: far bricks padded

// nch interleaved channels of `sb`-byte samples; channel c of voxel i is a distinct pattern, and
// a corner region is zero in every channel (an empty brick).
std::vector<unsigned char> channelBytes(int nch, int sb) {
    std::vector<unsigned char> b;
    for (int z = 0; z < kZ; ++z)
        for (int y = 0; y < kY; ++y)
            for (int x = 0; x < kX; ++x)
                for (int c = 0; c < nch; ++c) {
                    const bool empty = x >= 11 && y >= 7 && z >= 5;
                    const int v = empty ? 0 : 1 + (x * 7 + y * 3 + z * 11 + c * 50) % 250;
                    b.push_back((unsigned char)v);
                    if (sb == 2) b.push_back((unsigned char)(c * 40 + (x & 3)));
                }
    return b;
}

std::string makeStore(const CliTempDir& t, const std::string& name, int nch, SampleType type,
                      io::Interpretation in) {
    const auto bytes = channelBytes(nch, int(sampleBytes(type)));
    io::VolumeInfo info;
    info.dims = {kX, kY, kZ};
    info.sampleType = type;
    info.format = "memory";
    info.interpretation = in;
    info.channels.clear();
    const char* names[] = {"red", "green", "blue", "alpha"};
    for (int c = 0; c < nch; ++c)
        info.channels.push_back(
            {names[c],
             {uint8_t(c == 0 ? 255 : 0), uint8_t(c == 1 ? 255 : 0), uint8_t(c == 2 ? 255 : 0)}});
    std::vector<std::byte> data(bytes.size());
    std::memcpy(data.data(), bytes.data(), bytes.size());
    io::MemoryReader reader(info, std::move(data));
    store::ConvertOptions o;
    o.depth = 1;
    o.levels = 1;
    o.quiet = true;
    store::convertVolume(reader, t / name, o);
    return t / name;
}

std::vector<unsigned char> channelOf(const std::vector<unsigned char>& all, int nch, int sb,
                                     int c) {
    std::vector<unsigned char> out;
    for (size_t v = 0; v < all.size() / size_t(nch * sb); ++v)
        for (int b = 0; b < sb; ++b)
            out.push_back(all[(v * size_t(nch) + size_t(c)) * size_t(sb) + size_t(b)]);
    return out;
}

template <class T>
T at(const std::vector<unsigned char>& h, size_t off) {
    T v;
    std::memcpy(&v, h.data() + off, sizeof v);
    return v;
}

/// Level 0 extracted with ARGS.
std::vector<unsigned char> extract(const CliTempDir& t, const std::string& store,
                                   const std::string& name, const std::string& args) {
    return extractBytes(t, store, name, "--level 0 " + args);
}

/// A store's source bytes (channelBytes(nch, sb)) and the store extracted whole as NIfTI;
/// extracted as raw, it is checked to be the source byte for byte.
struct Whole {
    std::vector<unsigned char> src, nii;
};
Whole extractWhole(const CliTempDir& t, const std::string& store, int nch, int sb) {
    Whole w{channelBytes(nch, sb), {}};
    EXPECT_EQ(extract(t, store, "all.raw", ""), w.src);
    w.nii = extract(t, store, "all.nii", "");
    return w;
}

}  // namespace

TEST(ChannelsCli, ExtractRgbAllChannelsAndOneChannelByteExact) {
    CliTempDir t;
    const auto store = makeStore(t, "rgb", 3, SampleType::UInt8, io::Interpretation::Rgb);
    const auto [src, nii] = extractWhole(t, store, 3, 1);
    ASSERT_EQ(nii.size(), 352u + src.size());
    EXPECT_EQ(at<int16_t>(nii, 40), 3);    // dim[0]
    EXPECT_EQ(at<int16_t>(nii, 70), 128);  // DT_RGB24
    EXPECT_EQ(at<int16_t>(nii, 72), 24);   // bitpix
    EXPECT_TRUE(std::equal(nii.begin() + 352, nii.end(), src.begin()));
    for (int c = 0; c < 3; ++c) {
        const std::string k = std::to_string(c);
        EXPECT_EQ(extract(t, store, "c" + k + ".raw", "--channel " + k), channelOf(src, 3, 1, c))
            << "channel " << c;
    }
    const auto one = extract(t, store, "c1.nii", "--channel 1");
    EXPECT_EQ(at<int16_t>(one, 70), 2);  // DT_UINT8
    EXPECT_EQ(one.size(), 352u + size_t(kX) * kY * kZ);
    expectOneLineError(
        runVoxwall("extract " + store + " " + (t / "x.raw") + " --level 0 --channel 3"), 2,
        "--channel 3");
}

TEST(ChannelsCli, ExtractThreeChannelUint16AsFiveDimensionalNifti) {
    CliTempDir t;
    const auto store = makeStore(t, "mc", 3, SampleType::UInt16, io::Interpretation::Multichannel);
    const auto [src, nii] = extractWhole(t, store, 3, 2);
    ASSERT_EQ(nii.size(), 352u + src.size());
    EXPECT_EQ(at<int16_t>(nii, 40), 5);    // dim[0]: x, y, z, t, channel
    EXPECT_EQ(at<int16_t>(nii, 48), 1);    // dim[4] = 1 time point
    EXPECT_EQ(at<int16_t>(nii, 50), 3);    // dim[5] = C
    EXPECT_EQ(at<int16_t>(nii, 70), 512);  // DT_UINT16
    // Channel the slowest axis: channel 0's volume, then channel 1's, then channel 2's.
    std::vector<unsigned char> planar;
    for (int c = 0; c < 3; ++c) {
        const auto one = channelOf(src, 3, 2, c);
        planar.insert(planar.end(), one.begin(), one.end());
    }
    EXPECT_TRUE(std::equal(nii.begin() + 352, nii.end(), planar.begin()));
    EXPECT_EQ(extract(t, store, "c2.raw", "--channel 2"), channelOf(src, 3, 2, 2));
}

TEST(ChannelsCli, InfoListsTheChannels) {
    CliTempDir t;
    const auto store = makeStore(t, "rgb", 3, SampleType::UInt8, io::Interpretation::Rgb);
    const auto r = runVoxwall("info " + store);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("channels     3 (rgb"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("channel 1    #00ff00 green"), std::string::npos) << r.out;
    const auto j = runVoxwall("info " + store + " --json");
    ASSERT_EQ(j.exitCode, 0) << j.out;
    const auto js = nlohmann::json::parse(j.out);
    ASSERT_EQ(js["channels"].size(), 3u);
    EXPECT_EQ(js["channels"][2]["name"], "blue");
    EXPECT_EQ(js["channels"][2]["colour"], "#0000ff");
    EXPECT_EQ(js["interpretation"], "rgb");
    EXPECT_EQ(js["bytes_raw"], uint64_t(kX) * kY * kZ * 3);
    // A single-channel store lists its one grey channel.
    const auto g = nlohmann::json::parse(runVoxwall("info " + phantomStore(t) + " --json").out);
    EXPECT_EQ(g["channels"].size(), 1u);
    EXPECT_EQ(g["interpretation"], "grey");
}
