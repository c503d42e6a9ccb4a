// fuzz/seeds.cpp — writes the brick and manifest seeds of the checked-in corpus with voxwall's
// own encoder (run by fuzz/make_corpus.sh; not a fuzz target).
//
//   fuzz_seeds OUT   writes OUT/brick/*.vxb, OUT/manifest/*.json and OUT/shard/*.bin
//
// Bricks: uint8 and uint16, levels 0..3, smooth data and noise, lossless and lossy (threshold),
// so that every chunk kind and plane count is in the corpus. Manifests: those of SeedStores.h's
// small real stores (dims not multiples of the brick size, empty bricks left out).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "SeedStores.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/store/OctantPath.h"

using namespace voxwall;
using namespace voxwall::store;
namespace fs = std::filesystem;

namespace {

void writeFile(const fs::path& p, const void* data, size_t n) {
    std::ofstream f(p, std::ios::binary);
    f.write(static_cast<const char*>(data), std::streamsize(n));
    if (!f) throw std::runtime_error("cannot write " + p.string());
}

template <class C>
EncodedBrick makeBrick(Vec3i dims, int levels, SampleType type, bool noise, uint32_t threshold,
                       uint32_t seed) {
    std::mt19937 rng(seed);
    const int32_t hi = int32_t(sampleMax(type));
    std::vector<C> v(size_t(dims.product()));
    for (int64_t z = 0; z < dims.z; ++z)
        for (int64_t y = 0; y < dims.y; ++y)
            for (int64_t x = 0; x < dims.x; ++x) {
                const int32_t smooth = int32_t((x * 7 + y * 5 + z * 3) % (hi + 1));
                v[size_t((z * dims.y + y) * dims.x + x)] =
                    C(noise ? int32_t(rng() % uint32_t(hi + 1)) : smooth);
            }
    return encodeBrick<C>(v, dims, levels, type, threshold, 3);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_seeds OUT\n");
        return 2;
    }
    const fs::path out = argv[1];
    fs::create_directories(out / "brick");
    fs::create_directories(out / "manifest");

    struct Shape {
        Vec3i dims;
        int levels;
        SampleType type;
        bool noise;
        uint32_t threshold;
    };
    const std::vector<Shape> bricks = {
        {{8, 8, 8}, 0, SampleType::UInt8, false, 0},
        {{8, 8, 8}, 2, SampleType::UInt8, false, 0},
        {{16, 8, 8}, 3, SampleType::UInt8, true, 0},
        {{8, 8, 8}, 2, SampleType::UInt8, true, 9},
        {{8, 8, 8}, 1, SampleType::UInt16, false, 0},
        {{16, 16, 8}, 3, SampleType::UInt16, true, 0},
        {{8, 8, 8}, 2, SampleType::UInt16, true, 300},
    };
    uint32_t seed = 1;
    for (const auto& s : bricks) {
        const EncodedBrick b =
            s.type == SampleType::UInt8
                ? makeBrick<int16_t>(s.dims, s.levels, s.type, s.noise, s.threshold, seed)
                : makeBrick<int32_t>(s.dims, s.levels, s.type, s.noise, s.threshold, seed);
        const std::string name = std::string(sampleTypeName(s.type)) + "_" +
                                 std::to_string(s.dims.x) + "x" + std::to_string(s.dims.y) + "x" +
                                 std::to_string(s.dims.z) + "_l" + std::to_string(s.levels) +
                                 (s.noise ? "_noise" : "_smooth") + (s.threshold ? "_lossy" : "") +
                                 ".vxb";
        writeFile(out / "brick" / name, b.bytes.data(), b.bytes.size());
        ++seed;
    }

    int n = 0;
    for (const auto& st : fuzz::seedStores()) {
        const std::string text = st.manifest.toJson().dump(1);
        writeFile(out / "manifest" / ("store" + std::to_string(n++) + ".json"), text.data(),
                  text.size());
    }

    // shard: a one-shard store's shard file (mode byte 0: 16^3 uint8, depth 2, 1 level, bricks
    // of 4^3 at 5 of the 64 cells) and a depth-4 store's shard table (mode byte 1: 3 shards).
    fs::create_directories(out / "shard");
    Manifest m;
    m.dims = {16, 16, 16};
    m.depth = 2;
    m.levels = 1;
    m.brickSize = brickSizeFor(m.dims, m.depth, m.levels);
    m.layout = BrickLayout::Shards;
    m.sharded.shardDepth = 2;
    std::vector<std::byte> shard{std::byte{0}};
    std::vector<BrickRecord> records;
    for (int64_t cell : {0, 3, 17, 42, 63}) {
        const EncodedBrick b =
            makeBrick<int16_t>(m.brickSize, 1, SampleType::UInt8, cell % 2 == 1, 0, uint32_t(cell));
        BrickRecord r;
        r.index = {cell % 4, cell / 4 % 4, cell / 16};
        r.minValue = 0;
        r.maxValue = 255;
        r.offset = shard.size() - 1;
        for (int k = 0; k <= m.levels; ++k) r.prefixBytes.push_back(b.header.prefixBytes(k));
        records.push_back(r);
        shard.insert(shard.end(), b.bytes.begin(), b.bytes.end());
    }
    const auto index = encodeShardIndex(records, shard.size() - 1, m);
    shard.insert(shard.end(), index.begin(), index.end());
    writeFile(out / "shard" / "shard_5_bricks.bin", shard.data(), shard.size());
    std::vector<ShardEntry> entries;
    for (int64_t cell : {0, 5, 63}) {
        ShardEntry e;
        e.cell = {cell % 4, cell / 4 % 4, cell / 16};
        e.bricks = uint32_t(1 + cell % 7);
        e.maxValue = 200;
        e.fileBytes = 4096;
        entries.push_back(e);
    }
    std::vector<std::byte> table{std::byte{1}};
    const auto t = encodeShardTable(2, 4, entries);
    table.insert(table.end(), t.begin(), t.end());
    writeFile(out / "shard" / "table_3_shards.bin", table.data(), table.size());

    // shard, mode byte 2: the packed level 1 of a 256 x 256 x 64 store of no wavelet levels, 3 of
    // its 8 bricks of 64 x 64 x 16 stored.
    Manifest mu;
    mu.dims = {256, 256, 64};
    mu.levels = 0;
    std::vector<std::byte> level{std::byte{2}};
    std::vector<UpperBrick> upper;
    for (int64_t cell : {0, 3, 6}) {
        const Vec3i size = kUpperBrickSize;
        const EncodedBrick b =
            makeBrick<int16_t>(size, 0, SampleType::UInt8, cell % 2 == 1, 0, uint32_t(cell));
        UpperBrick u;
        u.index = {cell % 2, cell / 2 % 2, cell / 4};
        u.bytes = b.bytes.size();
        u.maxValue = 255;
        u.offset = level.size() - 1;
        upper.push_back(u);
        level.insert(level.end(), b.bytes.begin(), b.bytes.end());
    }
    const auto upperIndex = encodeUpperIndex(upper, level.size() - 1, 1, mu);
    level.insert(level.end(), upperIndex.begin(), upperIndex.end());
    writeFile(out / "shard" / "level_3_bricks.bin", level.data(), level.size());
    return 0;
}
