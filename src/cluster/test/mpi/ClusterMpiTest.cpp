// ClusterMpiTest.cpp — `voxwall render` under `mpirun -np N`: the same mosaic as one process,
// levels that switch on every tile in the same frame, and faults that end the job quickly with
// one message naming the rank. Runs the built voxwall through mpirun (label "mpi").
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "MpiTestUtil.h"
#include "voxwall/render/Image.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace voxwall::test;

const std::string kWall = std::string(VOXWALL_SOURCE_DIR) + "/src/cluster/test/data/wall-4x2.json";

/// A 4x2 wall at small scale: view and budgets such that every tile shows data, levels differ
/// between tiles, and the fallback is coarser than all of them.
const std::string kWallArgs =
    " --wall " + kWall + " --zoom 1.9 --budget 24k --fallback-budget 500 ";
const std::string kView = kWallArgs + "--rotate 15,35,0 ";

int countLines(const std::string& text, const std::string& what) {
    int n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

class ClusterMpi : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        sDir = fs::temp_directory_path() / ("voxwall-cluster-mpi-" + std::to_string(::getpid()));
        fs::remove_all(sDir);
        fs::create_directories(sDir);
        const std::string raw = (sDir / "vol.raw").string();
        ASSERT_EQ(shell(kExe + " synth " + raw + " --dims 96,80,72").exitCode, 0);
        ASSERT_EQ(shell(kExe + " convert " + raw + " " + store() +
                        " --dims 96,80,72 --levels 4 --depth 2 --no-progress")
                      .exitCode,
                  0);
        // The same volume converted differently: another store, another manifest.
        ASSERT_EQ(shell(kExe + " convert " + raw + " " + (sDir / "other.store").string() +
                        " --dims 96,80,72 --levels 3 --depth 2 --no-progress")
                      .exitCode,
                  0);
        std::ofstream(sDir / "path.json") << R"([
  {"view": {"rotate": [0, 0, 0]}, "interacting": true, "frames": 3, "to": {"rotate": [15, 35, 0]}},
  {"until": "refined"},
  {"frames": 2},
  {"interacting": true, "frames": 2, "to": {"rotate": [25, 60, 0]}},
  {"frames": 1},
  {"until": "refined"}
])";
    }
    static void TearDownTestSuite() { fs::remove_all(sDir); }
    static std::string store() { return (sDir / "s.store").string(); }
    static std::string dir(const std::string& name) { return (sDir / name).string(); }
    // `good` ranks render the job's store and `bad` ranks `badStore` (into `out`): the job ends
    // within 30 s with one error line, naming the first bad rank.
    static ShellResult renderWithOtherStore(int good, int bad, const std::string& badStore,
                                            const std::string& out) {
        const auto r = shell(mpirun(good) + kExe + " -q render " + store() + kView + "--out " +
                             out + " : -np " + std::to_string(bad) + " " + kExe + " -q render " +
                             badStore + kView + "--out " + out);
        EXPECT_NE(r.exitCode, 0) << r.out;
        EXPECT_LT(r.seconds, 30);
        EXPECT_EQ(countLines(r.out, "voxwall: error:"), 1) << r.out;
        EXPECT_NE(r.out.find("voxwall: error: rank " + std::to_string(good) + " (host "),
                  std::string::npos)
            << r.out;
        return r;
    }
    static json stats(const std::string& out) {
        return json::parse(std::ifstream(fs::path(out) / "stats.json"));
    }
    static fs::path sDir;
};
fs::path ClusterMpi::sDir;

int maxDiff(const voxwall::render::Image& a, const voxwall::render::Image& b) {
    if (a.width != b.width || a.height != b.height) return 999;
    int m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        m = std::max(m, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
    return m;
}

/// A /proc file's text ("" if the process is gone: no stream, which throws on ESRCH).
std::string readProcFile(const std::string& path) {
    std::string out;
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) return out;
    char buf[4096];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) out.append(buf, size_t(n));
    ::close(fd);
    return out;
}

/// The processes (other than this one) whose command line mentions `marker`: what a test's
/// mpirun left behind.
std::vector<pid_t> processesMentioning(const std::string& marker) {
    std::vector<pid_t> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc", ec)) {
        const std::string name = e.path().filename();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        const pid_t pid = std::stoi(name);
        if (pid == ::getpid()) continue;
        const std::string cmd = readProcFile(e.path() / "cmdline");
        if (cmd.find(marker) != std::string::npos) out.push_back(pid);
    }
    return out;
}

/// A stopped rank must not outlive its job: none may be left, and any that is gets SIGCONT and
/// SIGKILL so that no test leaves a process behind.
void expectNoRankLeft(const std::string& marker) {
    auto left = processesMentioning(marker);
    for (int i = 0; i < 50 && !left.empty(); ++i) {  // mpirun's kills may take a moment
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        left = processesMentioning(marker);
    }
    EXPECT_TRUE(left.empty()) << left.size() << " processes left behind";
    for (pid_t pid : left) {
        ::kill(pid, SIGCONT);
        ::kill(pid, SIGKILL);
    }
}

/// Whether a process whose command line mentions `marker` is stopped (state T).
bool anyStopped(const std::string& marker) {
    for (pid_t pid : processesMentioning(marker)) {
        const std::string stat = readProcFile("/proc/" + std::to_string(pid) + "/stat");
        const size_t paren = stat.rfind(") ");
        if (paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] == 'T')
            return true;
    }
    return false;
}

/// A run of a job in which a rank stops, and how long the job went on after the stop: from
/// when a watcher thread first saw a stopped process of the job (polling /proc every 20 ms) to
/// the end of the run; -1 if it never saw one.
struct StoppedRun {
    Run run;
    double afterStopS = -1;
};

StoppedRun runWatchingForStop(const std::string& cmd, const std::string& marker) {
    using Clock = std::chrono::steady_clock;
    std::atomic<bool> done{false};
    std::optional<Clock::time_point> seen;
    std::thread watcher([&] {
        while (!done) {
            if (!seen && anyStopped(marker)) seen = Clock::now();
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    });
    StoppedRun r;
    r.run = shell(cmd);
    const auto end = Clock::now();
    done = true;
    watcher.join();
    if (seen) r.afterStopS = std::chrono::duration<double>(end - *seen).count();
    return r;
}

/// The deadline the stop tests set (VOXWALL_MPI_DEADLINE; 3 s was too short for a start-up
/// under load), and how much longer than the wait that notices a stop the job may go on after
/// it on this (loaded, 2-core) machine: the abort and Open MPI's kills. kJobS bounds a whole
/// job (start-up, frames, the wait) loosely: under `stress` one took 26 s.
constexpr int kDeadline = 5;
constexpr double kMargin = 10;
constexpr double kJobS = 60;

/// mpirun under `timeout`, so that a regression hangs no test run (stdin: mpirun would forward
/// it, and in timeout's process group a terminal would stop it).
/// The first "voxwall: error:" line ("" if none).
std::string errorLine(const std::string& out) {
    const size_t at = out.find("voxwall: error:");
    return at == std::string::npos ? std::string() : out.substr(at, out.find('\n', at) - at);
}

std::string boundedMpirun(int np, const std::string& env) {
    return "timeout -k 5 120 </dev/null " +
           mpirun(np, env + " -x VOXWALL_MPI_DEADLINE=" + std::to_string(kDeadline));
}

/// A 5-rank render of `job` (the store and flags) into `out` in which `fault` stops a rank: the
/// job ends with exit 5 and no rank left, within `stopS` + kMargin of the stop and kJobS in all.
Run stoppedJob(const std::string& fault, const std::string& job, const std::string& out,
               double stopS) {
    const auto [r, afterStopS] =
        runWatchingForStop(boundedMpirun(5, "-x VOXWALL_DEBUG_FAULT=" + fault) + kExe +
                               " -q render " + job + "--out " + out,
                           out);
    expectNoRankLeft(out);
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_GE(afterStopS, 0) << "no stopped rank seen";
    EXPECT_LT(afterStopS, stopS + kMargin) << r.out;
    EXPECT_LT(r.seconds, kJobS) << r.out;
    return r;
}

TEST_F(ClusterMpi, FiveRanksGiveTheMosaicOfOneProcess) {
    const auto one = shell(kExe + " -q render " + store() + kView + "--out " + dir("one"));
    ASSERT_EQ(one.exitCode, 0) << one.out;
    const auto five =
        shell(mpirun(5) + kExe + " -q render " + store() + kView + "--out " + dir("five"));
    ASSERT_EQ(five.exitCode, 0) << five.out;
    using voxwall::render::readPng;
    const auto a = readPng(dir("one") + "/wall.png"), b = readPng(dir("five") + "/wall.png");
    EXPECT_LE(maxDiff(a, b), 2);
    EXPECT_GT(voxwall::render::psnr(a, b), 45.0);
    // Every tile image, written by the rank that drew it, equals the single-process one.
    const json s1 = stats(dir("one")), s5 = stats(dir("five"));
    EXPECT_EQ(s5["ranks"], 5);
    std::map<std::pair<int, int>, json> levels1;
    for (const auto& t : s1["tiles"]) levels1[{t["col"], t["row"]}] = t["level"];
    std::set<int> ranks, tileLevels;
    ASSERT_EQ(s5["tiles"].size(), 8u);
    for (const auto& t : s5["tiles"]) {
        const int c = t["col"], r = t["row"];
        EXPECT_EQ(t["level"], (levels1[{c, r}])) << c << "," << r;
        ASSERT_FALSE(t["level"].is_null()) << "every tile should show data";
        tileLevels.insert(t["level"].get<int>());
        ranks.insert(t["rank"].get<int>());
        const std::string name = "/tile_" + std::to_string(c) + "_" + std::to_string(r) + ".png";
        EXPECT_LE(maxDiff(readPng(dir("one") + name), readPng(dir("five") + name)), 2) << name;
    }
    EXPECT_EQ(ranks, (std::set<int>{1, 2, 3, 4}));  // the config's 4 nodes, one rank each
    EXPECT_GE(tileLevels.size(), 2u) << "the test view should give tiles different levels";
    // Node n's tiles are column n: rank n+1 draws them.
    for (const auto& t : s5["tiles"]) EXPECT_EQ(t["rank"].get<int>(), t["col"].get<int>() + 1);
}

TEST_F(ClusterMpi, OtherRankCountsSpreadTheTilesWithAWarning) {
    const auto three =
        shell(mpirun(3) + kExe + " -q render " + store() + kView + "--out " + dir("three"));
    ASSERT_EQ(three.exitCode, 0) << three.out;
    EXPECT_NE(three.out.find("4 nodes but there are 2 render ranks"), std::string::npos)
        << three.out;
    const auto one = shell(kExe + " -q render " + store() + kView + "--out " + dir("one3"));
    ASSERT_EQ(one.exitCode, 0) << one.out;
    using voxwall::render::readPng;
    EXPECT_LE(maxDiff(readPng(dir("one3") + "/wall.png"), readPng(dir("three") + "/wall.png")), 2);
}

// --renderer is each node's own: here one node draws with GL, the other on the CPU.
TEST_F(ClusterMpi, EachNodeHasItsOwnRenderer) {
    const auto r = shell(mpirun(2) + kExe + " -q render " + store() + kView +
                         "--renderer gl --out " + dir("mixed") + " : -np 1 " + kExe +
                         " -q render " + store() + kView + "--renderer cpu --out " + dir("mixed"));
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(stats(dir("mixed"))["renderer"], "cpu 1, gl 1");
}

using Levels = std::map<std::pair<int, int>, int>;

/// Checks the refinement invariants of a camera-path run; returns the last frame's levels.
/// A still run is the frames between two interactions (the view does not change in it). In it
/// every tile's level must be a function of the frame's target alone — the fallback's level
/// while the target is at or above it, else max(target, the tile's final level) — which says
/// that all tiles switch in the same frame and that they only go finer, since the target only
/// decreases.
Levels checkRefinement(const json& s) {
    const int fb = s["fallback_level"];
    const auto& frames = s["frames"];
    EXPECT_EQ(frames.size(), s["frame_count"].get<size_t>());
    std::vector<std::vector<size_t>> runs;
    bool inRun = false;
    for (size_t i = 0; i < frames.size(); ++i) {
        const auto& f = frames[i];
        if (f["interacting"]) {
            inRun = false;
            for (const auto& t : f["tiles"]) {
                EXPECT_TRUE(t["fallback"].get<bool>())
                    << "frame " << i << ": interacting shows the fallback";
                EXPECT_EQ(t["level"], fb);
            }
            continue;
        }
        if (!inRun) runs.emplace_back();
        inRun = true;
        runs.back().push_back(i);
    }
    EXPECT_EQ(runs.size(), 2u);
    Levels last;
    int steps = 0;
    for (const auto& run : runs) {
        Levels final;
        for (const auto& t : frames[run.back()]["tiles"]) final[{t["col"], t["row"]}] = t["level"];
        EXPECT_TRUE(frames[run.back()]["full_detail"].get<bool>());
        int prevTarget = INT32_MAX;
        for (size_t i : run) {
            const auto& f = frames[i];
            const int target = f["target"];
            EXPECT_LE(target, prevTarget)
                << "frame " << i << ": the target went coarser while still";
            if (target < prevTarget && prevTarget != INT32_MAX) ++steps;
            prevTarget = target;
            EXPECT_EQ(f["tiles"].size(), 8u);
            for (const auto& t : f["tiles"]) {
                const std::pair<int, int> k{t["col"], t["row"]};
                const int want = target >= fb ? fb : std::max(target, final[k]);
                EXPECT_EQ(t["level"].get<int>(), want)
                    << "frame " << i << " tile " << k.first << "," << k.second;
                EXPECT_EQ(t["fallback"].get<bool>(), target >= fb) << "frame " << i;
            }
        }
        last = final;
    }
    EXPECT_GE(steps, 6) << "the still runs should refine in several steps";
    EXPECT_EQ(s["refinements"].size(), 2u);
    return last;
}

TEST_F(ClusterMpi, CameraPathSwitchesEveryTileInTheSameFrame) {
    const std::string args =
        " -q render " + store() + kView + "--camera-path " + dir("path.json") + " --refine-ms 20 ";
    const auto five = shell(mpirun(5) + kExe + args + "--out " + dir("path5"));
    ASSERT_EQ(five.exitCode, 0) << five.out;
    const json s = stats(dir("path5"));
    const auto last = checkRefinement(s);
    // Each tile stops at its own budget level: that of a plain render of the final view.
    const auto plain = shell(kExe + " -q render " + store() + kWallArgs +
                             "--rotate 25,60,0 --out " + dir("plain"));
    ASSERT_EQ(plain.exitCode, 0) << plain.out;
    for (const auto& t : stats(dir("plain"))["tiles"])
        EXPECT_EQ((last.at({t["col"], t["row"]})), t["level"].get<int>())
            << t["col"] << "," << t["row"];
    // One mosaic per frame.
    const int frames = s["frame_count"];
    EXPECT_TRUE(fs::exists(dir("path5") + "/frames/frame_0000.png"));
    char name[64];
    std::snprintf(name, sizeof name, "/frames/frame_%04d.png", frames - 1);
    EXPECT_TRUE(fs::exists(dir("path5") + name));
    // One process (no mpirun) runs the same path to the same last picture.
    const auto one = shell(kExe + args + "--out " + dir("path1"));
    ASSERT_EQ(one.exitCode, 0) << one.out;
    checkRefinement(stats(dir("path1")));
    using voxwall::render::readPng;
    EXPECT_LE(maxDiff(readPng(dir("path1") + "/wall.png"), readPng(dir("path5") + "/wall.png")), 2);
}

TEST_F(ClusterMpi, MissingStoreOnOneRankEndsTheJobWithOneMessage) {
    const auto r = renderWithOtherStore(4, 1, dir("nowhere.store"), dir("m"));
    EXPECT_NE(r.out.find("nowhere.store"), std::string::npos) << r.out;
}

TEST_F(ClusterMpi, DifferentStoreOnOneRankEndsTheJob) {
    const auto r = renderWithOtherStore(3, 2, dir("other.store"), dir("d"));
    EXPECT_NE(r.out.find("differs"), std::string::npos) << r.out;
    // The store rank 3 opened, not rank 0's: "the store .../other.store differs from ...".
    EXPECT_NE(r.out.find("the store " + dir("other.store") + " differs"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find(store() + ";"), std::string::npos) << r.out;
}

TEST_F(ClusterMpi, KilledRankEndsTheJobQuickly) {
    const auto r =
        shell(mpirun(5, "-x VOXWALL_DEBUG_FAULT=kill:2:4") + kExe + " -q render " + store() +
              kView + "--camera-path " + dir("path.json") + " --refine-ms 0 --out " + dir("k"));
    EXPECT_NE(r.exitCode, 0) << r.out;
    EXPECT_LT(r.seconds, 30);
    EXPECT_NE(r.out.find("rank 2"), std::string::npos) << r.out;  // Open MPI names the dead rank
}

TEST_F(ClusterMpi, HungRankTimesOutWithItsName) {
    const auto r =
        shell(boundedMpirun(5, "-x VOXWALL_DEBUG_FAULT=hang:3:2") + kExe + " -q render " + store() +
              kView + "--camera-path " + dir("path.json") + " --refine-ms 0 --out " + dir("h"));
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_LT(r.seconds, kJobS);
    EXPECT_EQ(countLines(r.out, "voxwall: error:"), 1) << r.out;
    // (Another node that is slow under load may be named along with it.)
    EXPECT_NE(errorLine(r.out).find("rank 3 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("did not finish frame 2 within 5 s"), std::string::npos) << r.out;
    expectNoRankLeft(dir("h"));
}

// SIGSTOP (the process itself, at a fault point) on a node before the first start-up meeting:
// the front-end names it after the deadline.
TEST_F(ClusterMpi, NodeStoppedAtStartUpEndsTheJobNamingIt) {
    const ShellResult r = stoppedJob("stop:2:start", store() + kView, dir("ss"), kDeadline + 5);
    EXPECT_EQ(countLines(r.out, "voxwall: error:"), 1) << r.out;
    EXPECT_NE(errorLine(r.out).find("rank 2 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("did not come to start-up meeting 1 within 10 s"), std::string::npos)
        << r.out;
}

// SIGSTOP on a node mid-run (before drawing frame 2 of a camera path).
TEST_F(ClusterMpi, NodeStoppedMidRunEndsTheJobNamingIt) {
    const ShellResult r = stoppedJob(
        "stop:3:2", store() + kView + "--camera-path " + dir("path.json") + " --refine-ms 0 ",
        dir("sm"), kDeadline);
    EXPECT_EQ(countLines(r.out, "voxwall: error:"), 1) << r.out;
    EXPECT_NE(errorLine(r.out).find("rank 3 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("did not finish frame 2 within 5 s"), std::string::npos) << r.out;
}

// SIGSTOP on the front-end mid-run (before it sends frame 2): the nodes' deadline ends the job,
// rank 1 naming rank 0.
TEST_F(ClusterMpi, FrontEndStoppedMidRunEndsTheJobNamingIt) {
    const ShellResult r = stoppedJob(
        "stop:0:2", store() + kView + "--camera-path " + dir("path.json") + " --refine-ms 0 ",
        dir("sf"), kDeadline + 3);
    EXPECT_GE(countLines(r.out, "voxwall: error:"), 1) << r.out;
    EXPECT_NE(r.out.find("voxwall: error: rank 1 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(": rank 0 (host "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("did not send frame 2 within 8 s"), std::string::npos) << r.out;
}

}  // namespace
