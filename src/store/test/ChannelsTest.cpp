// Colour and multi-channel stores: the reversible colour transform, multi-channel
// bricks, lossless round trips with every level checked against the box-filter contract per
// channel, empty bricks, the manifest's channel fields, and single-channel stores in the version-1
// format.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <random>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/test/BoxMean.h"
#include "voxwall/wavelet/ColourTransform.h"

using namespace voxwall;
using namespace voxwall::store;
using nlohmann::json;
namespace fs = std::filesystem;
using test::expectEditRefused;
using test::quiet;
using test::TempDir;

namespace {

// A volume of nch interleaved channels: an ellipsoid of correlated noisy values (channel c is a
// common smooth base plus c * 20 plus noise, so a colour transform has something to gain) on a
// zero background, and a small cube near the origin corner where only the last channel is set.
std::vector<std::byte> channelVolume(Vec3i d, SampleType t, int nch, uint32_t seed) {
    std::mt19937 rng(seed);
    const int64_t maxv = sampleMax(t);
    std::uniform_int_distribution<int64_t> noise(-maxv / 16, maxv / 16);
    const size_t sb = sampleBytes(t);
    std::vector<std::byte> data(size_t(d.product()) * size_t(nch) * sb);
    auto put = [&](size_t i, int64_t v) {
        v = std::clamp<int64_t>(v, 0, maxv);
        if (sb == 1)
            data[i] = std::byte(uint8_t(v));
        else {
            const uint16_t u = uint16_t(v);
            std::memcpy(&data[2 * i], &u, 2);
        }
    };
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x) {
                const double u = (x + 0.5) / d.x - 0.5, v = (y + 0.5) / d.y - 0.5,
                             w = (z + 0.5) / d.z - 0.5;
                const bool inside = u * u + v * v + w * w < 0.06;
                const bool corner = x < 4 && y < 4 && z < 4;
                const double base = maxv * (0.3 + 0.4 * (u + 0.5));
                const size_t voxel = size_t((z * d.y + y) * d.x + x) * size_t(nch);
                for (int c = 0; c < nch; ++c) {
                    int64_t val = 0;
                    if (inside)
                        val = int64_t(base) + c * (maxv / 12) + noise(rng);
                    else if (corner && c == nch - 1)
                        val = maxv / 3;
                    put(voxel + size_t(c), val);
                }
            }
    return data;
}

io::MemoryReader channelReader(Vec3i d, SampleType t, int nch, io::Interpretation in,
                               std::vector<std::byte> data) {
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = t;
    info.format = "memory";
    info.interpretation = in;
    info.channels.resize(size_t(nch));
    for (int c = 0; c < nch; ++c) {
        info.channels[size_t(c)].name = "ch" + std::to_string(c);
        info.channels[size_t(c)].colour = {uint8_t(40 * c), 255, uint8_t(255 - 30 * c)};
    }
    return io::MemoryReader(info, std::move(data));
}

double sampleAt(const std::vector<std::byte>& data, SampleType t, size_t i) {
    if (t == SampleType::UInt8) return double(uint8_t(data[i]));
    uint16_t v;
    std::memcpy(&v, &data[2 * i], 2);
    return v;
}

// Every level of every channel against the box-filter mean of the source (with the store's edge
// replication beyond the volume): max error and mean error, per channel.
void expectBoxMeans(const VolumeStore& store, const std::vector<std::byte>& src, double maxTol,
                    double biasTol, const std::string& what) {
    const Manifest& m = store.manifest();
    const Vec3i d = m.dims;
    const int nch = m.channelCount();
    for (int k = 1; k <= m.levels; ++k) {
        const auto v = store.readLevel(k);
        ASSERT_EQ(v.channels, nch);
        const Vec3i ld = v.dims();
        const int64_t s = int64_t{1} << k;
        for (int c = 0; c < nch; ++c) {
            const auto [maxErr, bias] = voxwall::test::boxMeanError(
                d, s, ld,
                [&](int64_t x, int64_t y, int64_t z) {
                    return sampleAt(src, m.sampleType, size_t((z * d.y + y) * d.x + x) * nch + c);
                },
                [&](int64_t x, int64_t y, int64_t z) {
                    return sampleAt(v.data, m.sampleType,
                                    size_t((z * ld.y + y) * ld.x + x) * nch + c);
                });
            EXPECT_LE(maxErr, maxTol) << what << " level " << k << " channel " << c;
            EXPECT_LT(std::abs(bias), biasTol) << what << " level " << k << " channel " << c;
        }
    }
}

// The samples of level-0 box `box` of an interleaved source.
std::vector<std::byte> cut(const std::vector<std::byte>& src, Vec3i d, size_t voxelBytes,
                           const Box3i& box) {
    std::vector<std::byte> out;
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            const size_t at = size_t((z * d.y + y) * d.x + box.lo.x) * voxelBytes;
            out.insert(out.end(), src.begin() + std::ptrdiff_t(at),
                       src.begin() + std::ptrdiff_t(at + size_t(box.hi.x - box.lo.x) * voxelBytes));
        }
    return out;
}

}  // namespace

TEST(ColourTransform, ExactlyReversibleOnEveryRgbTripleWithinNineBits) {
    int64_t bad = 0;
    int16_t yMin = 0, yMax = 0, cMin = 0, cMax = 0;
    for (int r = 0; r < 256; ++r)
        for (int g = 0; g < 256; ++g)
            for (int b = 0; b < 256; ++b) {
                int16_t y, cb, cr, r2, g2, b2;
                wavelet::rctForward<int16_t>(int16_t(r), int16_t(g), int16_t(b), y, cb, cr);
                wavelet::rctInverse<int16_t>(y, cb, cr, r2, g2, b2);
                bad += (r2 != r || g2 != g || b2 != b);
                // The defining formulas, with floor as integer division of a non-negative sum.
                bad += (y != (r + 2 * g + b) / 4 || cb != b - g || cr != r - g);
                yMin = std::min(yMin, y);
                yMax = std::max(yMax, y);
                cMin = std::min<int16_t>(cMin, std::min(cb, cr));
                cMax = std::max<int16_t>(cMax, std::max(cb, cr));
            }
    EXPECT_EQ(bad, 0);
    EXPECT_EQ(yMin, 0);
    EXPECT_EQ(yMax, 255);
    EXPECT_EQ(cMin, -255);
    EXPECT_EQ(cMax, 255);
}

TEST(BrickFile, MultiChannelBricksDecodeEachChannelAsASingleChannelBrickWould) {
    // Without the colour transform, channel c of a C-channel brick decodes to exactly what a
    // single-channel brick of channel c decodes to, at every level; with it, level 0 is the
    // input. Header: version 2, C and the transform flag; level k is one prefix for all channels.
    std::mt19937 rng(4);
    const Vec3i dims{12, 4, 8};
    const int levels = 2, nch = 3;
    const size_t n = size_t(dims.product());
    std::uniform_int_distribution<int> dist(0, 255);
    std::vector<int16_t> planar(n * nch);
    for (auto& v : planar) v = int16_t(dist(rng));
    for (bool rct : {false, true}) {
        std::vector<int16_t> values = planar;
        if (rct)
            for (size_t i = 0; i < n; ++i)
                wavelet::rctForward(planar[i], planar[n + i], planar[2 * n + i], values[i],
                                    values[n + i], values[2 * n + i]);
        std::vector<int16_t> scratch = values;
        const EncodedBrick enc =
            encodeBrick<int16_t>(scratch, dims, levels, SampleType::UInt8, 0, 1, nch, rct);
        const BrickHeader h = parseBrickHeader(enc.bytes, "b.vxb");
        EXPECT_EQ(h.channels, nch);
        EXPECT_EQ(h.rct, rct);
        EXPECT_EQ(uint8_t(enc.bytes[4]), 2);
        EXPECT_EQ(h.chunkBytes.size(), size_t(levels + 1) * nch);
        EXPECT_EQ(h.prefixBytes(0), enc.bytes.size());
        for (int level = 0; level <= levels; ++level) {
            const Vec3i d = ceilDiv(dims, int64_t{1} << level);
            const size_t m = size_t(d.product());
            // Only the prefix: a decoder given more would hide a layout error.
            const auto prefix = std::span(enc.bytes).first(size_t(h.prefixBytes(level)));
            std::vector<uint8_t> got(m * nch);
            decodeBrickSamples<uint8_t>(prefix, h, level, SampleType::UInt8, "b.vxb", got.data(),
                                        d.x, d.x * d.y);
            for (int c = 0; c < nch; ++c) {
                if (rct && level > 0) break;
                std::vector<uint8_t> expect(m);
                if (rct) {
                    for (size_t i = 0; i < m; ++i) expect[i] = uint8_t(planar[size_t(c) * n + i]);
                } else {
                    std::vector<int16_t> one(values.begin() + std::ptrdiff_t(size_t(c) * n),
                                             values.begin() + std::ptrdiff_t(size_t(c + 1) * n));
                    const EncodedBrick single =
                        encodeBrick<int16_t>(one, dims, levels, SampleType::UInt8, 0, 1);
                    EXPECT_EQ(uint8_t(single.bytes[4]), 1);
                    EXPECT_EQ(uint8_t(single.bytes[7]), 0);
                    const auto ref = decodeBrick<int16_t>(single.bytes, single.header, level,
                                                          SampleType::UInt8, "s.vxb");
                    for (size_t i = 0; i < m; ++i) expect[i] = uint8_t(ref[i]);
                }
                for (size_t i = 0; i < m; ++i)
                    ASSERT_EQ(got[i * nch + size_t(c)], expect[i])
                        << "rct " << rct << " level " << level << " channel " << c << " at " << i;
            }
        }
        // One byte short of level 0's prefix is refused, not read past.
        EXPECT_THROW(decodeBrickSamples<uint8_t>(
                         std::span(enc.bytes).first(enc.bytes.size() - 1), h, 0, SampleType::UInt8,
                         "b.vxb", std::vector<uint8_t>(n * nch).data(), dims.x, dims.x * dims.y),
                     FormatError);
    }
}

TEST(ChannelStore, RgbUint8LosslessAtEveryLevelWithEmptyBricks) {
    const Vec3i d{37, 29, 23};  // odd: far bricks padded
    const auto src = channelVolume(d, SampleType::UInt8, 3, 11);
    for (auto choice :
         {ColourTransformChoice::Auto, ColourTransformChoice::None, ColourTransformChoice::Rct}) {
        TempDir tmp;
        auto reader = channelReader(d, SampleType::UInt8, 3, io::Interpretation::Rgb, src);
        ConvertOptions o = quiet(2, 2);
        o.colourTransform = choice;
        const Manifest m = convertVolume(reader, tmp.path / "s", o);
        const std::string what = choice == ColourTransformChoice::Auto   ? "auto"
                                 : choice == ColourTransformChoice::None ? "none"
                                                                         : "rct";
        EXPECT_EQ(m.interpretation, io::Interpretation::Rgb);
        ASSERT_EQ(m.channelCount(), 3);
        EXPECT_EQ(m.channels[1].name, "ch1");
        EXPECT_EQ(colourText(m.channels[1].colour), "#28ffe1");
        EXPECT_EQ(m.formatVersion, 2);
        if (choice != ColourTransformChoice::Auto) {
            EXPECT_EQ(m.rct, choice == ColourTransformChoice::Rct);
        }
        EXPECT_LT(m.bricks.size(), size_t(m.bricksTotal()));  // some bricks are empty
        EXPECT_EQ(m.bytesRaw(), uint64_t(d.product()) * 3);
        VolumeStore store(tmp.path / "s");
        EXPECT_EQ(store.manifest().channels, m.channels);
        EXPECT_EQ(store.manifest().rct, m.rct);
        const auto l0 = store.readLevel(0);
        EXPECT_EQ(l0.channels, 3);
        EXPECT_TRUE(l0.data == src) << what;
        const Box3i box{{3, 5, 2}, {30, 28, 19}};
        EXPECT_TRUE(store.readBox(0, box).data == cut(src, d, 3, box)) << what;
        store.setCache(std::make_shared<BrickCache>(64u << 20));
        EXPECT_TRUE(store.readBox(0, box).data == cut(src, d, 3, box)) << what << " cached";
        // The cache holds C samples per voxel of every brick it decoded.
        const Vec3i bs = m.brickSize;
        EXPECT_EQ(store.cache()->stats().bytesCached % uint64_t(bs.product() * 3), 0u);
        EXPECT_GT(store.cache()->stats().bytesCached, 0u);
        store.setCache(nullptr);
        // With the transform, coarse R, G, B come from coarse Y, Cb, Cr (the inverse applied to
        // low-passes): unbiased as well, but the inverse's floor((Cb + Cr) / 4) adds to the
        // wavelet's rounding, so the bound is 2 rather than 1.5 (1.75 measured here).
        expectBoxMeans(store, src, m.rct ? 2.0 : 1.5, 0.1, what);
    }
}

TEST(ChannelStore, ThreeChannelUint16LosslessWithPerChannelRanges) {
    const Vec3i d{33, 20, 27};
    const auto src = channelVolume(d, SampleType::UInt16, 3, 12);
    TempDir tmp;
    auto reader = channelReader(d, SampleType::UInt16, 3, io::Interpretation::Multichannel, src);
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(2, 2));
    EXPECT_EQ(m.interpretation, io::Interpretation::Multichannel);
    EXPECT_FALSE(m.rct);
    VolumeStore store(tmp.path / "s");
    EXPECT_TRUE(store.readLevel(0).data == src);
    expectBoxMeans(store, src, 1.5, 0.1, "uint16");
    // The brick at the origin holds the corner cube that only the last channel has: it is
    // stored (empty only if every channel is), and its ranges are per channel.
    const auto origin = std::find_if(m.bricks.begin(), m.bricks.end(), [](const BrickRecord& b) {
        return b.index == Vec3i{0, 0, 0};
    });
    ASSERT_NE(origin, m.bricks.end());
    ASSERT_EQ(origin->channelMax.size(), 3u);
    EXPECT_EQ(origin->channelMax[0], 0u);
    EXPECT_EQ(origin->channelMax[1], 0u);
    EXPECT_EQ(origin->channelMax[2], 65535u / 3);
    EXPECT_EQ(origin->maxValue, 65535u / 3);
    // A box of only that cube reads it back in channel 2 alone.
    const auto v = store.readBox(0, {{0, 0, 0}, {4, 4, 4}});
    EXPECT_EQ(v.data, cut(src, d, 6, {{0, 0, 0}, {4, 4, 4}}));
    EXPECT_EQ(sampleAt(v.data, SampleType::UInt16, 2), 21845.0);
}

TEST(ChannelStore, ThresholdIsRefusedForSeveralChannels) {
    const Vec3i d{8, 8, 8};
    TempDir tmp;
    auto reader = channelReader(d, SampleType::UInt8, 2, io::Interpretation::Multichannel,
                                channelVolume(d, SampleType::UInt8, 2, 1));
    ConvertOptions o = quiet(0, 1);
    o.threshold = 3;
    EXPECT_THROW(convertVolume(reader, tmp.path / "s", o), ValueError);
    EXPECT_FALSE(fs::exists(tmp.path / "s"));
}

namespace {

fs::path channelStore(const TempDir& tmp) {
    const Vec3i d{16, 16, 16};
    auto reader = channelReader(d, SampleType::UInt8, 3, io::Interpretation::Rgb,
                                channelVolume(d, SampleType::UInt8, 3, 5));
    ConvertOptions o = quiet(1, 2);
    o.colourTransform = ColourTransformChoice::Rct;
    convertVolume(reader, tmp.path / "s", o);
    return tmp.path / "s";
}

}  // namespace

TEST(ChannelStore, ManifestWithBadChannelsIsRefused) {
    TempDir tmp;
    const auto s = channelStore(tmp);
    ASSERT_NO_THROW(VolumeStore{s});
    const json ch = {{"name", "x"}, {"colour", "#ffffff"}};
    expectEditRefused(s, "no channels", [](json& j) { j["channels"] = json::array(); });
    expectEditRefused(s, "17 channels",
                      [&](json& j) { j["channels"] = json(std::vector(17, ch)); });
    expectEditRefused(s, "channels not a list", [](json& j) { j["channels"] = "rgb"; });
    expectEditRefused(s, "2 channels for 3-channel bricks", [&](json& j) {
        j["channels"] = json::array({ch, ch});
        j["interpretation"] = "multichannel";
        for (auto& b : j["bricks"]) {
            b["channel_min"] = {0, 0};
            b["channel_max"] = {b["max"], b["max"]};
        }
    });
    expectEditRefused(s, "long name",
                      [](json& j) { j["channels"][0]["name"] = std::string(65, 'a'); });
    expectEditRefused(s, "empty name", [](json& j) { j["channels"][0]["name"] = ""; });
    expectEditRefused(s, "control character", [](json& j) { j["channels"][0]["name"] = "a\nb"; });
    expectEditRefused(s, "name not text", [](json& j) { j["channels"][0]["name"] = 3; });
    for (const char* bad : {"red", "#12345", "#1234567", "#gg0000", "ffffff#", ""})
        expectEditRefused(s, std::string("colour ") + bad,
                          [&](json& j) { j["channels"][1]["colour"] = bad; });
    expectEditRefused(s, "rgba with 3", [](json& j) { j["interpretation"] = "rgba"; });
    expectEditRefused(s, "grey with 3", [](json& j) { j["interpretation"] = "grey"; });
    expectEditRefused(s, "unknown", [](json& j) { j["interpretation"] = "cmyk"; });
    expectEditRefused(s, "transform", [](json& j) { j["colour_transform"] = "ycocg"; });
    expectEditRefused(s, "rct on multichannel",
                      [](json& j) { j["interpretation"] = "multichannel"; });
    expectEditRefused(s, "version 1 with 3", [](json& j) { j["format_version"] = 1; });
    expectEditRefused(s, "channel_min missing",
                      [](json& j) { j["bricks"][0].erase("channel_min"); });
    expectEditRefused(s, "channel_max short", [](json& j) {
        j["bricks"][0]["channel_max"] = {1, 2};
    });
    expectEditRefused(s, "channel range reversed", [](json& j) {
        j["bricks"][0]["channel_min"][0] = 200;
        j["bricks"][0]["channel_max"][0] = 100;
    });
    expectEditRefused(s, "min disagrees", [](json& j) {
        j["bricks"][0]["min"] = 0;
        j["bricks"][0]["channel_min"] = {1, 1, 1};
    });
    // A transform the bricks do not have: the first brick disagrees.
    const std::string good = readTextFile(s / kManifestName);
    json j = json::parse(good);
    j["colour_transform"] = "none";
    std::ofstream(s / kManifestName) << j.dump(1);
    EXPECT_THROW(VolumeStore{s}, FormatError);
    std::ofstream(s / kManifestName) << good;
}

TEST(ChannelStore, SingleChannelStoresKeepTheVersionOneFormat) {
    // A single-channel store is written in the version-1 format (format_version 1, brick
    // version 1 with a zero channels byte), and a manifest without the channel keys (a
    // version-1 store) reads as one grey channel, sample for sample the same.
    const Vec3i d{20, 18, 22};
    const auto src = test::blobVolume(d, SampleType::UInt8, 7);
    TempDir tmp;
    auto reader = test::memoryReader(d, SampleType::UInt8, src);
    const Manifest m = convertVolume(reader, tmp.path / "s", quiet(1, 2));
    const json written = json::parse(readTextFile(tmp.path / "s" / kManifestName));
    EXPECT_EQ(written["format_version"], 1);
    EXPECT_FALSE(written["bricks"][0].contains("channel_min"));
    const auto brick = readFile(brickFilePath(tmp.path / "s", m.bricks[0].path));
    EXPECT_EQ(uint8_t(brick[4]), 1);
    EXPECT_EQ(uint8_t(brick[7]), 0);
    json old = written;
    old.erase("channels");
    old.erase("interpretation");
    old.erase("colour_transform");
    std::ofstream(tmp.path / "s" / kManifestName) << old.dump(1);
    VolumeStore store(tmp.path / "s");
    EXPECT_EQ(store.manifest().channelCount(), 1);
    EXPECT_EQ(store.manifest().interpretation, io::Interpretation::Grey);
    EXPECT_FALSE(store.manifest().rct);
    const auto v = store.readLevel(0);
    EXPECT_EQ(v.channels, 1);
    EXPECT_TRUE(v.data == src);
}

namespace voxwall::store {
namespace {

// The converter's range scan (vectorised per row: 16 N lanes, uint16 through flipped int16,
// then a scalar tail) against a brute-force scan: every brick's per-channel minimum and maximum,
// for values over the whole uint16 range, rows whose length is no multiple of 16 N, grey and
// 2-4 channels, uint8 and uint16.
TEST(ChannelStore, BrickRangesAreExactPerChannel) {
    for (const SampleType t : {SampleType::UInt8, SampleType::UInt16})
        for (const int nch : {1, 2, 3, 4}) {
            const Vec3i d{37, 21, 19};
            const size_t sb = sampleBytes(t);
            std::vector<std::byte> src(size_t(d.product()) * size_t(nch) * sb);
            std::mt19937 rng(uint32_t(7 * nch + int(sb)));
            for (size_t i = 0; i < src.size(); ++i) src[i] = std::byte(uint8_t(rng()));
            TempDir tmp;
            auto reader = channelReader(
                d, t, nch, nch == 1 ? io::Interpretation::Grey : io::Interpretation::Multichannel,
                src);
            const Manifest m = convertVolume(reader, tmp.path / "s", quiet(2, 1));
            const std::string what = fmt::format("{} x{}", sampleTypeName(t), nch);
            ASSERT_EQ(m.bricks.size(), size_t(m.bricksTotal())) << what;
            for (const auto& b : m.bricks) {
                std::vector<uint32_t> lo(size_t(nch), 0xffffffffu), hi(size_t(nch), 0);
                for (int64_t z = b.box.lo.z; z < b.box.hi.z; ++z)
                    for (int64_t y = b.box.lo.y; y < b.box.hi.y; ++y)
                        for (int64_t x = b.box.lo.x; x < b.box.hi.x; ++x)
                            for (int c = 0; c < nch; ++c) {
                                const size_t i = size_t(((z * d.y + y) * d.x + x) * nch + c) * sb;
                                uint32_t v = uint8_t(src[i]);
                                if (sb == 2) v |= uint32_t(uint8_t(src[i + 1])) << 8;
                                lo[size_t(c)] = std::min(lo[size_t(c)], v);
                                hi[size_t(c)] = std::max(hi[size_t(c)], v);
                            }
                if (nch > 1) {
                    EXPECT_EQ(b.channelMin, lo) << what;
                    EXPECT_EQ(b.channelMax, hi) << what;
                }
                EXPECT_EQ(b.minValue, *std::min_element(lo.begin(), lo.end())) << what;
                EXPECT_EQ(b.maxValue, *std::max_element(hi.begin(), hi.end())) << what;
            }
        }
}

}  // namespace
}  // namespace voxwall::store
