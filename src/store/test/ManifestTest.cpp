// Hostile manifests: every count and size is bounded, integers are strict, and the manifest is
// checked against a real brick file before readers allocate for it.
#include "voxwall/store/Manifest.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <limits>

#include <sys/stat.h>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::store;
using nlohmann::json;
namespace fs = std::filesystem;
using test::expectCorrupt;
using test::expectEditRefused;
using test::manifestOf;
using test::writeManifest;

namespace {

// A 16^3 uint8 store, depth 1, 2 levels: 8 bricks of 8^3.
fs::path smallStore(const test::TempDir& tmp) {
    auto reader = test::memoryReader({16, 16, 16}, SampleType::UInt8,
                                     test::blobVolume({16, 16, 16}, SampleType::UInt8, 5));
    ConvertOptions o;
    o.depth = 1;
    o.levels = 2;
    o.quiet = true;
    convertVolume(reader, tmp.path / "s", o);
    return tmp.path / "s";
}

}  // namespace

TEST(Manifest, TheStoreAsWrittenLoads) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    const Manifest m = Manifest::load(s);
    EXPECT_EQ(m.dims, (Vec3i{16, 16, 16}));
    EXPECT_FALSE(m.bricks.empty());
}

TEST(Manifest, DimsAreBoundedBeforeUse) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    const int64_t p31 = int64_t{1} << 31;
    // [2^31, 2^31, 4] crashed in decodeBrickSamples (SIGSEGV); 2^62 extracted into 0 bytes.
    for (json dims : {json{p31, p31, 4}, json{p31 - 1, p31 - 1, 4}, json{int64_t{1} << 62, 1, 1},
                      json{0, 16, 16}, json{-16, 16, 16}})
        expectEditRefused(s, "dims " + dims.dump(), [&](json& j) { j["dims"] = dims; });
    expectEditRefused(s, "brick_size 2^31", [&](json& j) { j["brick_size"] = json{p31, 8, 8}; });
}

TEST(Manifest, IntegersAreStrict) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    expectEditRefused(s, "levels 3.7", [](json& j) { j["levels"] = 3.7; });
    expectEditRefused(s, "levels 2.0", [](json& j) { j["levels"] = 2.0; });
    expectEditRefused(s, "levels \"2\"", [](json& j) { j["levels"] = "2"; });
    expectEditRefused(s, "depth 1.5", [](json& j) { j["depth"] = 1.5; });
    expectEditRefused(s, "dims 64.5", [](json& j) { j["dims"] = json{64.5, 16, 16}; });
    expectEditRefused(s, "dims 16.0", [](json& j) { j["dims"] = json{16.0, 16, 16}; });
    expectEditRefused(s, "background -1", [](json& j) { j["background"] = -1; });
    expectEditRefused(s, "brick min -1", [](json& j) { j["bricks"][0]["min"] = -1; });
    expectEditRefused(s, "brick max 256 for uint8", [](json& j) { j["bricks"][0]["max"] = 256; });
}

TEST(Manifest, LevelsAndDepthAreBounded) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    // levels 11 with its matching brick size (2048^3 bricks of a 16^3 volume) peaked at 8.2 GB
    // before "brick header disagrees".
    expectEditRefused(s, "levels 11", [](json& j) {
        j["depth"] = 0;
        j["levels"] = 11;
        j["brick_size"] = json{2048, 2048, 2048};
        j["bricks"] = json::array();
    });
    expectEditRefused(s, "depth 13", [](json& j) { j["depth"] = 13; });
    expectEditRefused(s, "levels -1", [](json& j) { j["levels"] = -1; });
}

TEST(Manifest, BrickListIsAnArrayWithoutDuplicates) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    expectEditRefused(s, "bricks null", [](json& j) { j["bricks"] = nullptr; });
    expectEditRefused(s, "bricks object", [](json& j) { j["bricks"] = json::object(); });
    expectEditRefused(s, "bricks missing", [](json& j) { j.erase("bricks"); });
    expectEditRefused(s, "duplicated brick",
                      [](json& j) { j["bricks"].push_back(j["bricks"][0]); });
    expectEditRefused(s, "brick path 9", [](json& j) { j["bricks"][0]["path"] = "9"; });
    expectEditRefused(s, "brick path ../x", [](json& j) { j["bricks"][0]["path"] = "../x"; });
}

TEST(Manifest, PrefixBytesAreBoundedAndShrinkTowardCoarseLevels) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    // -1 and 2^63 were exit 1 "vector::_M_default_append"; 3e9 at a coarse level allocated 2.9 GB.
    for (json bad : {json(-1), json(uint64_t{1} << 63), json(3000000000ull), json(1.5), json(0)})
        for (size_t k : {0u, 2u})
            expectEditRefused(s, "prefix_bytes[" + std::to_string(k) + "] " + bad.dump(),
                              [&](json& j) { j["bricks"][0]["prefix_bytes"][k] = bad; });
    expectEditRefused(s, "prefix_bytes growing", [](json& j) {
        auto& p = j["bricks"][0]["prefix_bytes"];
        p[2] = p[0].get<uint64_t>();
    });
    expectEditRefused(s, "prefix_bytes too few",
                      [](json& j) { j["bricks"][0]["prefix_bytes"].erase(0); });
}

TEST(Manifest, SpacingIsFiniteAndPositive) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    for (json bad : {json{0, 0, 0}, json{-1, 1, 1}, json{1, 1, "x"}, json{1, 1}, json(nullptr)})
        expectEditRefused(s, "spacing " + bad.dump(), [&](json& j) { j["spacing"] = bad; });
}

TEST(Manifest, FirstBrickMustAgreeBeforeAnythingIsAllocated) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    const json good = manifestOf(s);
    const std::string first = good["bricks"][0]["path"];
    // A valid-looking manifest that claims 256^3 bricks with 8 levels of the same volume, prefix
    // sizes within the real file: the brick's header says otherwise.
    expectEditRefused(
        s, "levels 8",
        [&](json& j) {
            j["depth"] = 0;
            j["levels"] = 8;
            j["brick_size"] = json{256, 256, 256};
            json b = j["bricks"][0];
            b["path"] = "r";
            const uint64_t size = b["prefix_bytes"][0];
            b["prefix_bytes"] = json::array();
            for (int k = 0; k <= 8; ++k) b["prefix_bytes"].push_back(size - uint64_t(k));
            j["bricks"] = json::array({b});
            fs::copy_file(brickFilePath(s, first), brickFilePath(s, "r"));
        },
        "r.vxb");
    fs::remove(brickFilePath(s, "r"));
    // A first brick of another size than its record.
    expectEditRefused(
        s, "file size",
        [&](json& j) {
            auto& p = j["bricks"][0]["prefix_bytes"];
            p[0] = p[0].get<uint64_t>() + 1;
        },
        first + ".vxb");
}

TEST(Manifest, AFifoInPlaceOfTheManifestOrABrickIsRefusedAtOnce) {
    test::TempDir tmp;
    const auto s = smallStore(tmp);
    const json good = manifestOf(s);
    const std::string first = good["bricks"][0]["path"];
    const std::string last = good["bricks"].back()["path"];
    // A brick read later (not the first, which load checks): readBox must refuse it, not block.
    fs::remove(brickFilePath(s, last));
    ASSERT_EQ(::mkfifo(brickFilePath(s, last).c_str(), 0644), 0);
    VolumeStore store(s);
    EXPECT_THROW(store.readLevel(0), IoError);
    fs::remove(brickFilePath(s, first));
    ASSERT_EQ(::mkfifo(brickFilePath(s, first).c_str(), 0644), 0);
    EXPECT_THROW(VolumeStore{s}, IoError);
    EXPECT_NO_THROW(Manifest::load(s));  // the manifest alone reads no brick
    fs::remove(s / kManifestName);
    ASSERT_EQ(::mkfifo((s / kManifestName).c_str(), 0644), 0);
    try {
        Manifest::load(s);
        ADD_FAILURE() << "a FIFO manifest loaded";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find(kManifestName), std::string::npos) << e.what();
    }
}

TEST(Manifest, ConvertRefusesASpacingTheManifestCouldNotHold) {
    // A reader's spacing goes into the manifest: what load refuses, convert must not write.
    test::TempDir tmp;
    for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
        io::VolumeInfo info;
        info.dims = {4, 4, 4};
        info.sampleType = SampleType::UInt8;
        info.spacing = {1, bad, 1};
        io::MemoryReader reader(info, std::vector<std::byte>(64, std::byte{1}));
        ConvertOptions o;
        o.quiet = true;
        EXPECT_THROW(convertVolume(reader, tmp.path / "s", o), FormatError) << bad;
        EXPECT_FALSE(fs::exists(tmp.path / "s"));
        EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));
    }
}
