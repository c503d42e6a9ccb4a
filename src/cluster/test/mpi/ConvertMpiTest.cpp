// `mpirun -np N voxwall convert`: the store of 1, 2 and 3 ranks is byte for byte one process's
// (the manifest's creation time aside), also where 3 ranks share one layer of shards, and a killed
// or stopped rank ends the job naming it, with no store and no STORE.partial left.
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "MpiTestUtil.h"
#include "voxwall/store/Converter.h"

using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

// 64 x 64 x 1024 uint8 (depth 6: 16 shards in 4 layers of shards, one level above the bricks):
// every 7th voxel set, the rest background, so that some bricks are empty.
class ConvertMpi : public ::testing::Test {
  protected:
    void SetUp() override {
        mDir = fs::temp_directory_path() / ("voxwall-convert-mpi-" + std::to_string(::getpid()));
        fs::remove_all(mDir);
        fs::create_directories(mDir);
        std::vector<char> v(64 * 64 * 1024, 0);
        for (size_t i = 0; i < v.size(); i += 7) v[i] = char((i / 7 * 13) % 251 + 1);
        for (size_t i = 64 * 64 * 300; i < 64 * 64 * 340; ++i) v[i] = 0;  // an empty slab
        std::ofstream(mDir / "v.raw", std::ios::binary).write(v.data(), std::streamsize(v.size()));
    }
    void TearDown() override { fs::remove_all(mDir); }
    std::string convert(const std::string& out) const {
        return " convert " + (mDir / "v.raw").string() + " " + (mDir / out).string() +
               " --dims 64,64,1024 --type uint8 --depth 6 --levels 1 --no-progress";
    }
    // The first 512 x 256 x 32 voxels of v.raw: one layer of 4 x 4 shards (bricks of 8 x 4 x 2,
    // one level above the bricks).
    std::string convertOneLayer(const std::string& out) const {
        return " convert " + (mDir / "v.raw").string() + " " + (mDir / out).string() +
               " --dims 512,256,32 --type uint8 --depth 6 --levels 1 --no-progress";
    }
    // Every file of a store: its bytes, the manifest without its "created" time.
    std::map<std::string, std::string> files(const std::string& store) const {
        std::map<std::string, std::string> out;
        for (const auto& e : fs::recursive_directory_iterator(mDir / store)) {
            if (!e.is_regular_file()) continue;
            std::ifstream in(e.path(), std::ios::binary);
            std::string bytes{std::istreambuf_iterator<char>(in), {}};
            const std::string name = fs::relative(e.path(), mDir / store).string();
            if (name == "manifest.json") {
                auto j = nlohmann::json::parse(bytes);
                j["source"].erase("created");
                bytes = j.dump();
            }
            out[name] = bytes;
        }
        return out;
    }
    // Whether `name` is gone within 5 s (the janitor runs once rank 0 is gone).
    bool gone(const std::string& name) const {
        for (int i = 0; i < 50 && fs::exists(mDir / name); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        return !fs::exists(mDir / name);
    }
    fs::path mDir;
};

}  // namespace

TEST_F(ConvertMpi, OneTwoAndThreeRanksWriteTheSameStore) {
    const auto one = shell(kExe + convert("one"));
    ASSERT_EQ(one.exitCode, 0) << one.out;
    const auto ref = files("one");
    ASSERT_GT(ref.size(), 16u);
    for (int np : {1, 2, 3}) {
        const std::string name = "np" + std::to_string(np);
        const auto r = shell(mpirun(np) + kExe + convert(name));
        ASSERT_EQ(r.exitCode, 0) << r.out;
        EXPECT_EQ(files(name), ref) << np << " ranks";
        // The summary once, from rank 0.
        size_t lines = 0;
        for (size_t at = r.out.find("lossless"); at != std::string::npos;
             at = r.out.find("lossless", at + 1))
            ++lines;
        EXPECT_EQ(lines, 1u) << r.out;
    }
}

TEST_F(ConvertMpi, RanksBeyondTheLayersOfShardsShareALayer) {
    const auto one = shell(kExe + convertOneLayer("one"));
    ASSERT_EQ(one.exitCode, 0) << one.out;
    const auto ref = files("one");
    const auto r = shell(mpirun(3) + kExe + convertOneLayer("np3"));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(files("np3"), ref);
    // Each rank's share of the 16 shards holds stored shards (the ones it wrote).
    const auto m = voxwall::store::Manifest::load(mDir / "one");
    ASSERT_FALSE(m.upperLevels.empty());  // made from the three shares' planes
    std::vector<int> stored(3, 0);
    for (const auto& [name, bytes] : ref) {
        int x = 0, y = 0, z = 0;
        if (std::sscanf(name.c_str(), "bricks/s-%d-%d-%d.vxs", &x, &y, &z) != 3) continue;
        for (int rank = 0; rank < 3; ++rank)
            stored[size_t(rank)] += voxwall::store::shareShards(m, {rank, 3}).holds({x, y, z});
    }
    EXPECT_EQ(voxwall::store::shareShards(m, {2, 3}).end, 16);
    for (int rank = 0; rank < 3; ++rank) EXPECT_GT(stored[size_t(rank)], 0) << "rank " << rank;
    EXPECT_EQ(stored[0] + stored[1] + stored[2], int(m.sharded.shards));
}

TEST_F(ConvertMpi, RanksBeyondTheShardsAreNamedAndTheStoreIsTheSame) {
    // v.raw as 256 x 256 x 64 at depth 4: 16^3 bricks, one shard, so two of three ranks have
    // nothing to code.
    const std::string args =
        " --dims 256,256,64 --type uint8 --depth 4 --levels 1 --layout shards "
        "--no-progress";
    const std::string in = " convert " + (mDir / "v.raw").string() + " ";
    const auto one = shell(kExe + in + (mDir / "one").string() + args);
    ASSERT_EQ(one.exitCode, 0) << one.out;
    const auto r = shell(mpirun(3) + kExe + in + (mDir / "np3").string() + args);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("convert: 3 ranks for 1 shard: 2 of them have nothing to code"),
              std::string::npos)
        << r.out;
    EXPECT_EQ(one.out.find("nothing to code"), std::string::npos) << one.out;
    EXPECT_EQ(files("np3"), files("one"));
}

TEST_F(ConvertMpi, AKilledRankLeavesNoStoreAndNoPartialFolder) {
    const auto r = shell("timeout -k 5 60 </dev/null " +
                         mpirun(3, "-x VOXWALL_DEBUG_FAULT=kill:1:1") + kExe + convert("k"));
    EXPECT_NE(r.exitCode, 0) << r.out;
    EXPECT_LT(r.seconds, 30);
    EXPECT_NE(r.out.find("rank 1"), std::string::npos) << r.out;  // Open MPI names the dead rank
    EXPECT_FALSE(fs::exists(mDir / "k"));
    EXPECT_TRUE(gone("k.partial"));
}

TEST_F(ConvertMpi, AStoppedRankIsNamedAfterTheDeadline) {
    const auto r = shell("timeout -k 5 60 </dev/null " +
                         mpirun(3, "-x VOXWALL_DEBUG_FAULT=stop:2:1 -x VOXWALL_MPI_DEADLINE=5") +
                         kExe + convert("s"));
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_LT(r.seconds, 30);
    EXPECT_NE(r.out.find("voxwall: error: rank 2 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("sent no progress within 5 s"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(mDir / "s"));
    EXPECT_TRUE(gone("s.partial"));
}
