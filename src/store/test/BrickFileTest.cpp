#include "voxwall/store/BrickFile.h"

#include <gtest/gtest.h>

#include <random>

using namespace voxwall;
using namespace voxwall::store;

namespace {

// decodeBrickSamples (the read path: the last inverse step writes samples into a larger volume)
// against decodeBrick then a plain clamp-and-copy, at every level, on random bricks of odd and
// minimal shapes, lossless and lossy (whose values leave the sample range before the clamp).
template <class T>
void expectSamplesMatchDecodeBrick(SampleType type, uint32_t seed) {
    using C = std::conditional_t<std::is_same_v<T, uint8_t>, int16_t, int32_t>;
    struct Shape {
        Vec3i dims;
        int levels;
    };
    const Shape shapes[] = {{{1, 1, 1}, 0},   {{2, 2, 2}, 1},   {{6, 2, 10}, 1},
                            {{12, 4, 20}, 2}, {{8, 24, 16}, 3}, {{24, 8, 8}, 3}};
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int32_t> dist(0, int32_t(sampleMax(type)));
    for (const auto& [dims, levels] : shapes)
        for (uint32_t threshold : {0u, 40u}) {
            std::vector<C> values(size_t(dims.product()));
            for (auto& v : values) v = C(dist(rng));
            const EncodedBrick enc = encodeBrick<C>(values, dims, levels, type, threshold, 1);
            for (int level = 0; level <= levels; ++level) {
                const Vec3i d = ceilDiv(dims, int64_t{1} << level), big = d + Vec3i{2, 3, 1},
                            at{1, 2, 1};
                const auto ref = decodeBrick<C>(enc.bytes, enc.header, level, type, "ref");
                std::vector<T> expect(size_t(big.product()), T(0x5A)), got = expect;
                for (int64_t z = 0; z < d.z; ++z)
                    for (int64_t y = 0; y < d.y; ++y)
                        for (int64_t x = 0; x < d.x; ++x)
                            expect[size_t(((z + at.z) * big.y + y + at.y) * big.x + x + at.x)] =
                                T(ref[size_t((z * d.y + y) * d.x + x)]);
                decodeBrickSamples<T>(enc.bytes, enc.header, level, type, "got",
                                      got.data() + (at.z * big.y + at.y) * big.x + at.x, big.x,
                                      big.x * big.y);
                ASSERT_EQ(got, expect) << toString(dims) << " levels " << levels << " level "
                                       << level << " threshold " << threshold;
            }
        }
}

}  // namespace

TEST(BrickFile, DecodedSamplesMatchDecodeBrickUInt8) {
    expectSamplesMatchDecodeBrick<uint8_t>(SampleType::UInt8, 1);
}

TEST(BrickFile, DecodedSamplesMatchDecodeBrickUInt16) {
    expectSamplesMatchDecodeBrick<uint16_t>(SampleType::UInt16, 2);
}

namespace {

EncodedBrick smallBrick(int levels) {
    std::vector<int16_t> values(8 * 8 * 8);
    for (size_t i = 0; i < values.size(); ++i) values[i] = int16_t(i * 7 % 251);
    return encodeBrick<int16_t>(values, {8, 8, 8}, levels, SampleType::UInt8, 0, 1);
}

void putU64(std::vector<std::byte>& b, size_t at, uint64_t v) {
    for (size_t i = 0; i < 8; ++i) b[at + i] = std::byte(uint8_t(v >> (8 * i)));
}

}  // namespace

TEST(BrickFile, ChunkSizesThatWrapAreCorruptNotACrash) {
    // Chunk sizes whose sum wraps modulo 2^64 pass a "prefix >= sum" check; each chunk must be
    // bounded by the bytes read before it is used (it was subspan past the buffer: SIGSEGV).
    EncodedBrick enc = smallBrick(2);
    auto bytes = enc.bytes;
    const uint64_t c0 = enc.header.chunkBytes[0];
    putU64(bytes, 24, c0 + 4096);                            // chunk 0 runs past the file
    putU64(bytes, 32, uint64_t(0) - 4096 - 1);               // chunk 1 brings the sum back down
    const BrickHeader h = parseBrickHeader(bytes, "w.vxb");  // level 1's sum wraps to < size
    for (int level : {0, 1, 2}) {
        try {
            decodeBrick<int16_t>(bytes, h, level, SampleType::UInt8, "w.vxb");
            ADD_FAILURE() << "level " << level << " decoded";
        } catch (const voxwall::FormatError& e) {
            EXPECT_NE(std::string(e.what()).find("w.vxb"), std::string::npos) << e.what();
        }
        std::vector<uint8_t> out(8 * 8 * 8);
        EXPECT_THROW(decodeBrickSamples<uint8_t>(bytes, h, level, SampleType::UInt8, "w.vxb",
                                                 out.data(), 8, 64),
                     voxwall::FormatError);
    }
}

TEST(BrickFile, PrefixBytesSaturateInsteadOfWrapping) {
    EncodedBrick enc = smallBrick(1);
    auto bytes = enc.bytes;
    putU64(bytes, 24, UINT64_MAX - 10);
    putU64(bytes, 32, 100);
    const BrickHeader h = parseBrickHeader(bytes, "w.vxb");
    EXPECT_EQ(h.prefixBytes(0), UINT64_MAX);
    EXPECT_THROW(decodeBrick<int16_t>(bytes, h, 0, SampleType::UInt8, "w.vxb"),
                 voxwall::FormatError);
}

TEST(BrickFile, HeaderDimsAreBounded) {
    // 2^31 per axis (and products past 2^48) are refused as corrupt, before anything is sized.
    EncodedBrick enc = smallBrick(0);
    auto bytes = enc.bytes;
    for (size_t at : {8, 12, 16}) {
        bytes[at] = std::byte{0};
        bytes[at + 1] = std::byte{0};
        bytes[at + 2] = std::byte{0};
        bytes[at + 3] = std::byte{0x80};
    }
    EXPECT_THROW(parseBrickHeader(bytes, "w.vxb"), voxwall::FormatError);
    auto b2 = enc.bytes;  // 2^31-1 x 2^31-1 x 8: each axis fine, the product is not
    for (size_t at : {8, 12}) {
        b2[at] = std::byte{0xff};
        b2[at + 1] = std::byte{0xff};
        b2[at + 2] = std::byte{0xff};
        b2[at + 3] = std::byte{0x7f};
    }
    EXPECT_THROW(parseBrickHeader(b2, "w.vxb"), voxwall::FormatError);
}
