// Hostile stores and outputs as a user meets them: what convert --force deletes, a
// locked output, corrupt manifests, FIFOs, out-of-range options, and an interrupted extract.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "CliTestUtil.h"

using namespace voxwall::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A 16x16x16 uint8 store of a gradient, depth 1, 2 levels.
std::string smallStore(const CliTempDir& t, const std::string& name = "s") {
    std::vector<unsigned char> v(16 * 16 * 16);
    for (size_t i = 0; i < v.size(); ++i) v[i] = (unsigned char)(1 + i % 200);
    writeBytes(t / "v.raw", v);
    const auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / name) +
                              " --dims 16,16,16 --type uint8 --depth 1 --levels 2 --no-progress");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return t / name;
}

json readJson(const fs::path& p) {
    std::ifstream f(p);
    return json::parse(f);
}

void writeJson(const fs::path& p, const json& j) {
    std::ofstream(p) << j.dump(1);
}

std::string timedVoxwall(const std::string& args) {
    // `timeout`: a blocking open (a FIFO) must show as a failure, not hang the test run.
    return "timeout 20 " + std::string(VOXWALL_EXE) + " " + args + " 2>&1";
}

}  // namespace

TEST(StoreRobustnessCli, ForceDoesNotDeleteAFolderThatIsNotAStore) {
    CliTempDir t;
    smallStore(t, "src");
    fs::create_directories(t.path / "victim/bricks");
    fs::create_directories(t.path / "victim/important");
    writeBytes(t / "victim/important/data.bin", {1, 2, 3});
    expectOneLineError(runVoxwall("convert " + (t / "v.raw") + " " + (t / "victim") +
                                  " --dims 16,16,16 --type uint8 --force --no-progress"),
                       3, (t / "victim"));
    EXPECT_EQ(readBytes(t / "victim/important/data.bin"), (std::vector<unsigned char>{1, 2, 3}));
    // A store with a file of the user's in it is not replaced either; the store stays as it was.
    writeBytes(t / "src/notes.txt", {'x'});
    expectOneLineError(runVoxwall("convert " + (t / "v.raw") + " " + (t / "src") +
                                  " --dims 16,16,16 --type uint8 --force --no-progress"),
                       3, "notes.txt");
    EXPECT_TRUE(fs::exists(t.path / "src/notes.txt"));
    EXPECT_EQ(runVoxwall("info " + (t / "src")).exitCode, 0);
    fs::remove(t.path / "src/notes.txt");
    EXPECT_EQ(runVoxwall("convert " + (t / "v.raw") + " " + (t / "src") +
                         " --dims 16,16,16 --type uint8 --force --no-progress")
                  .exitCode,
              0);
}

TEST(StoreRobustnessCli, ASecondConvertIntoALockedOutputIsRefused) {
    CliTempDir t;
    const auto s = smallStore(t);
    // This process plays the first convert: it holds the lock on s.partial's marker.
    fs::create_directories(t.path / "s.partial");
    const int fd = ::open((t.path / "s.partial/.voxwall-convert").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX), 0);
    const std::string conv = "convert " + (t / "v.raw") + " " + s +
                             " --dims 16,16,16 --type uint8 --levels 1 --force --no-progress";
    const auto r = runVoxwall(conv);
    expectOneLineError(r, 3, s);
    EXPECT_NE(r.out.find("another convert"), std::string::npos) << r.out;
    EXPECT_EQ(readJson(t.path / "s/manifest.json")["levels"], 2);  // the old store, untouched
    ::close(fd);
    EXPECT_EQ(runVoxwall(conv).exitCode, 0);
    EXPECT_EQ(readJson(t.path / "s/manifest.json")["levels"], 1);
    EXPECT_FALSE(fs::exists(t.path / "s.partial"));
}

TEST(StoreRobustnessCli, CorruptManifestsAreExit4NamingTheManifest) {
    CliTempDir t;
    const auto s = smallStore(t);
    const fs::path mf = fs::path(s) / "manifest.json";
    const json good = readJson(mf);
    const int64_t p62 = int64_t{1} << 62;
    const std::vector<std::pair<std::string, std::function<void(json&)>>> edits = {
        {"prefix_bytes -1", [](json& j) { j["bricks"][0]["prefix_bytes"][0] = -1; }},
        {"prefix_bytes 2^63",
         [](json& j) { j["bricks"][0]["prefix_bytes"][0] = uint64_t{1} << 63; }},
        {"prefix_bytes 3e9", [](json& j) { j["bricks"][0]["prefix_bytes"][2] = 3000000000ull; }},
        {"spacing 0",
         [](json& j) {
             j["spacing"] = json{0, 0, 0};
         }},
        {"spacing negative",
         [](json& j) {
             j["spacing"] = json{1, -1, 1};
         }},
        {"dims 2^62, no bricks",
         [&](json& j) {
             j["dims"] = json{p62, 1, 1};
             j["bricks"] = json::array();
         }},
        {"dims 2^31",
         [](json& j) {
             j["dims"] = json{int64_t{1} << 31, int64_t{1} << 31, 4};
         }},
        {"bricks null", [](json& j) { j["bricks"] = nullptr; }},
        {"levels 3.7", [](json& j) { j["levels"] = 3.7; }},
        {"dims 64.5", [](json& j) { j["dims"][0] = 64.5; }},
        {"duplicated brick", [](json& j) { j["bricks"].push_back(j["bricks"][0]); }},
        {"levels 11",
         [](json& j) {
             j["depth"] = 0;
             j["levels"] = 11;
             j["brick_size"] = json{2048, 2048, 2048};
         }},
    };
    for (const auto& [what, edit] : edits) {
        json j = good;
        edit(j);
        writeJson(mf, j);
        SCOPED_TRACE(what);
        expectOneLineError(runVoxwall("info " + s), 4, "manifest.json");
        expectOneLineError(runVoxwall("extract " + s + " " + (t / "o.raw") + " --level 0"), 4,
                           "manifest.json");
        EXPECT_FALSE(fs::exists(t.path / "o.raw"));
    }
}

TEST(StoreRobustnessCli, AFifoInPlaceOfTheManifestOrABrickIsRefusedAtOnce) {
    CliTempDir t;
    const auto s = smallStore(t);
    const json m = readJson(fs::path(s) / "manifest.json");
    const fs::path last =
        fs::path(s) / "bricks" / (m["bricks"].back()["path"].get<std::string>() + ".vxb");
    fs::remove(last);
    ASSERT_EQ(::mkfifo(last.c_str(), 0644), 0);
    auto r = runShellCommand(timedVoxwall("extract " + s + " " + (t / "o.raw") + " --level 0"));
    EXPECT_EQ(r.exitCode, 3) << r.out;
    EXPECT_NE(r.out.find(last.filename().string()), std::string::npos) << r.out;
    EXPECT_LT(r.seconds, 10);
    fs::remove(fs::path(s) / "manifest.json");
    ASSERT_EQ(::mkfifo((fs::path(s) / "manifest.json").c_str(), 0644), 0);
    r = runShellCommand(timedVoxwall("info " + s));
    EXPECT_EQ(r.exitCode, 3) << r.out;
    EXPECT_NE(r.out.find("manifest.json"), std::string::npos) << r.out;
    EXPECT_LT(r.seconds, 10);
}

TEST(StoreRobustnessCli, ThreadsOutOfRangeIsAUsageError) {
    CliTempDir t;
    smallStore(t);
    const auto r = runVoxwall("convert " + (t / "v.raw") + " " + (t / "s2") +
                              " --dims 16,16,16 --type uint8 --threads 100000 --no-progress");
    expectOneLineError(r, 2, "--threads");
    EXPECT_FALSE(fs::exists(t.path / "s2"));
}

TEST(StoreRobustnessCli, SigtermDuringExtractRemovesThePartialFile) {
    CliTempDir t;
    // A synthetic all-background volume of 2 GB at level 0: no bricks, so it costs nothing to
    // make, and extract writes zeros for seconds (64 MB layers) — long enough to be interrupted.
    fs::create_directories(t.path / "big/bricks");
    json m = readJson(fs::path(smallStore(t)) / "manifest.json");
    m["dims"] = json{2048, 2048, 512};
    m["depth"] = 5;
    m["levels"] = 0;
    m["brick_size"] = json{64, 64, 16};
    m["bricks"] = json::array();
    writeJson(t.path / "big/manifest.json", m);
    const std::string out = t / "zeros.raw";
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int devnull = ::open("/dev/null", O_WRONLY);
        ::dup2(devnull, 1);
        ::dup2(devnull, 2);
        ::execl(VOXWALL_EXE, VOXWALL_EXE, "extract", (t / "big").c_str(), out.c_str(), "--level",
                "0", (char*)nullptr);
        ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!fs::exists(out + ".partial") && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_TRUE(fs::exists(out + ".partial")) << "extract never started writing";
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) GTEST_SKIP() << "extract finished first";
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
    EXPECT_FALSE(fs::exists(out + ".partial"));
    EXPECT_FALSE(fs::exists(out));
}
