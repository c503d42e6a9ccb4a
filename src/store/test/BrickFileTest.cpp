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
