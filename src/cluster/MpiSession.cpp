// MpiSession.cpp — init, start-up meetings, polling waits with deadlines, job abort.
#include "MpiSession.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/OptionNames.h"

namespace voxwall::cluster {

namespace {

MpiSession* gSession = nullptr;

/// Fixed-size record for the meetings (every rank sends the same number of bytes).
struct StatusRecord {
    int32_t code;
    int32_t fallbackLevel;
    uint64_t manifestHash;
    int32_t plain;
    char host[128];
    char message[640];
    char store[512];
    char info[256];
    char renderer[16];
};

void copyString(char* dst, size_t n, const std::string& s) {
    const size_t len = std::min(n - 1, s.size());
    std::memcpy(dst, s.data(), len);
    dst[len] = '\0';
}

/// How much longer than the front-end a rank waits (see MpiSession.h).
double extraWaitS(int rank) {
    return rank == 0 ? 0 : rank == 1 ? 3 : 5;
}
/// Start-up (MPI_Init, the meetings, MPI_Finalize) waits this much longer than a frame step:
/// the ranks start at different times, open the store and make their GL contexts.
constexpr double kStartExtraS = 5;

int launcherRank() {
    for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
        if (const char* v = std::getenv(var)) return std::atoi(v);
    return 0;
}

std::string hostName() {
    char name[256] = {};
    ::gethostname(name, sizeof name - 1);
    return name;
}

/// For the MPI calls that cannot be polled (MPI_Init, MPI_Finalize: Open MPI's PMIx fences
/// wait for every rank): if the call has not returned after the deadline, one line and exit 5,
/// so that mpirun ends the job instead of waiting forever for a stopped rank.
class Watchdog {
  public:
    Watchdog(double seconds, std::string line)
        : mThread([this, seconds, line = std::move(line)] {
              std::unique_lock lock(mMutex);
              if (mCv.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return mDone; }))
                  return;
              std::fprintf(stderr, "voxwall: error: %s\n", line.c_str());
              std::fflush(stderr);
              std::_Exit(kExitRuntime);
          }) {}
    ~Watchdog() {
        {
            std::lock_guard lock(mMutex);
            mDone = true;
        }
        mCv.notify_all();
        mThread.join();
    }

  private:
    std::mutex mMutex;
    std::condition_variable mCv;
    bool mDone = false;
    std::thread mThread;  // last: starts once the members above exist
};

}  // namespace

double mpiDeadlineS() {
    if (const char* env = std::getenv("VOXWALL_MPI_DEADLINE")) {
        char* end = nullptr;
        const double v = std::strtod(env, &end);
        if (end != env && *end == '\0' && v > 0 && v < 1e6) return v;
    }
    return 15;
}

MpiSession::MpiSession() {
    const int guess = launcherRank();
    const double initS = mpiDeadlineS() + extraWaitS(guess) + kStartExtraS;
    int provided = 0;
    {
        Watchdog dog(initS,
                     fmt::format("rank {} (host {}): MPI start-up (MPI_Init) did not finish "
                                 "within {:.0f} s: a rank did not start, or is stopped or hung",
                                 guess, hostName(), initS));
        if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
            throw RuntimeError("MPI_Init_thread failed");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &mRank);
    MPI_Comm_size(MPI_COMM_WORLD, &mSize);
    mDeadlineS = mpiDeadlineS() + extraWaitS(mRank);
    mStartDeadlineS = mDeadlineS + kStartExtraS;
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int len = 0;
    MPI_Get_processor_name(name, &len);
    mHost.assign(name, size_t(len));
    mHosts.assign(size_t(mSize), "?");
    mHosts[size_t(mRank)] = mHost;
    gSession = this;
    // Every rank's host, so that any message can name the rank it is about.
    std::vector<char> all(size_t(mSize) * MPI_MAX_PROCESSOR_NAME, '\0');
    try {
        gatherAtRoot(name, MPI_MAX_PROCESSOR_NAME, all, kTagHost,
                     "did not come to the start-up meeting (host names)");
        shareFromRoot(all, kTagHost, "did not answer at the start-up meeting (host names)");
    } catch (const NodeLostError& e) {
        abortJob(mRank == 0 ? fmt::format("{}; ending the job", e.what())
                            : fmt::format("{}: {}", who(), e.what()),
                 e.exitCode());
    }
    for (int r = 0; r < mSize; ++r)
        mHosts[size_t(r)].assign(&all[size_t(r) * MPI_MAX_PROCESSOR_NAME]);
}

MpiSession::~MpiSession() {
    gSession = nullptr;
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (finalized) return;
    Watchdog dog(mStartDeadlineS,
                 fmt::format("{}: MPI_Finalize did not finish within {:.0f} s: a rank is stopped, "
                             "hung or lost",
                             who(), mStartDeadlineS));
    MPI_Finalize();
}

MpiSession* MpiSession::current() {
    return gSession;
}

std::string MpiSession::who(int rank) const {
    return fmt::format("rank {} (host {})", rank,
                       rank >= 0 && rank < mSize ? mHosts[size_t(rank)] : "?");
}

void MpiSession::gatherAtRoot(const char* mine, size_t n, std::vector<char>& all, int tag,
                              const std::string& what) const {
    std::vector<MPI_Request> reqs;
    std::vector<int> owner;
    if (mRank == 0) {
        std::memcpy(all.data(), mine, n);
        for (int r = 1; r < mSize; ++r) {
            reqs.emplace_back();
            MPI_Irecv(&all[size_t(r) * n], int(n), MPI_BYTE, r, tag, MPI_COMM_WORLD, &reqs.back());
            owner.push_back(r);
        }
    } else {
        reqs.emplace_back();
        MPI_Isend(mine, int(n), MPI_BYTE, 0, tag, MPI_COMM_WORLD, &reqs.back());
        owner.push_back(0);
    }
    waitAll(reqs, owner, mStartDeadlineS, what);
}

void MpiSession::shareFromRoot(std::vector<char>& all, int tag, const std::string& what) const {
    std::vector<MPI_Request> reqs;
    std::vector<int> owner;
    if (mRank == 0) {
        for (int r = 1; r < mSize; ++r) {
            reqs.emplace_back();
            MPI_Isend(all.data(), int(all.size()), MPI_BYTE, r, tag, MPI_COMM_WORLD, &reqs.back());
            owner.push_back(r);
        }
    } else {
        reqs.emplace_back();
        MPI_Irecv(all.data(), int(all.size()), MPI_BYTE, 0, tag, MPI_COMM_WORLD, &reqs.back());
        owner.push_back(0);
    }
    waitAll(reqs, owner, mStartDeadlineS, what);
}

std::vector<RankInfo> MpiSession::meet(const RankStatus& s) {
    if (mMeetings == 0) faultPoint(-1);
    StatusRecord mine{};
    mine.code = s.code;
    mine.fallbackLevel = s.fallbackLevel;
    mine.manifestHash = s.manifestHash;
    mine.plain = s.plain ? 1 : 0;
    copyString(mine.host, sizeof mine.host, mHost);
    copyString(mine.message, sizeof mine.message, s.message);
    copyString(mine.store, sizeof mine.store, s.store);
    copyString(mine.info, sizeof mine.info, s.info);
    copyString(mine.renderer, sizeof mine.renderer, s.renderer);
    const int n = ++mMeetings;
    std::vector<char> bytes(size_t(mSize) * sizeof mine);
    auto table = [&] {
        std::vector<RankInfo> out;
        for (int r = 0; r < mSize; ++r) {
            StatusRecord rec;
            std::memcpy(&rec, &bytes[size_t(r) * sizeof rec], sizeof rec);
            out.push_back({r,
                           rec.host,
                           {rec.code, rec.message, rec.plain != 0, rec.manifestHash, rec.store,
                            rec.fallbackLevel, rec.info, rec.renderer}});
        }
        return out;
    };
    try {
        gatherAtRoot(reinterpret_cast<const char*>(&mine), sizeof mine, bytes, kTagMeet,
                     fmt::format("did not come to start-up meeting {}", n));
        if (mRank == 0) {
            // The line goes out before any rank learns the verdict: none can exit before it.
            const std::string line = verdictLine(table());
            if (!line.empty()) {
                std::fprintf(stderr, "%s\n", line.c_str());
                std::fflush(stderr);
            }
        }
        shareFromRoot(bytes, kTagMeet, fmt::format("did not answer at start-up meeting {}", n));
    } catch (const NodeLostError& e) {
        abortJob(mRank == 0 ? fmt::format("{}; ending the job", e.what())
                            : fmt::format("{}: {}", who(), e.what()),
                 e.exitCode());
    }
    return table();
}

int MpiSession::verdict(const std::vector<RankInfo>& all) const {
    for (const auto& r : all)
        if (r.status.code != 0) return r.status.code;
    for (const auto& r : all)
        if (r.status.manifestHash != all[0].status.manifestHash) return kExitFormat;
    return 0;
}

std::string MpiSession::verdictLine(const std::vector<RankInfo>& all) const {
    for (const auto& r : all)
        if (r.status.code != 0) {
            const std::string message = withOptionNames(r.status.message);
            if (r.status.plain)
                return r.rank == 0 ? fmt::format("voxwall: {}", message)
                                   : fmt::format("voxwall: {}: {}", who(r.rank), message);
            return fmt::format("voxwall: error: {}: {}", who(r.rank), message);
        }
    for (const auto& r : all)
        if (r.status.manifestHash != all[0].status.manifestHash)
            return fmt::format(
                "voxwall: error: {}: the store {} differs from the one {} reads ({}; manifest "
                "hash {:016x}, rank 0 has {:016x}); every node must read the same store",
                who(r.rank), r.status.store, who(0), all[0].status.store, r.status.manifestHash,
                all[0].status.manifestHash);
    return {};
}

void MpiSession::waitAll(std::vector<MPI_Request>& requests, const std::vector<int>& owner,
                         double timeoutS, const std::string& what) const {
    const auto t0 = std::chrono::steady_clock::now();
    Backoff backoff;
    for (;;) {
        bool all = true;
        for (auto& r : requests) {
            if (r == MPI_REQUEST_NULL) continue;
            int done = 0;
            MPI_Test(&r, &done, MPI_STATUS_IGNORE);
            all = all && done;
        }
        if (all) return;
        if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
            timeoutS) {
            std::vector<std::string> late;
            for (size_t i = 0; i < requests.size(); ++i)
                if (requests[i] != MPI_REQUEST_NULL && i < owner.size() && owner[i] >= 0 &&
                    std::find(late.begin(), late.end(), who(owner[i])) == late.end())
                    late.push_back(who(owner[i]));
            throw NodeLostError(fmt::format(
                "{} {} within {:.0f} s (stopped, hung, or lost its node)",
                late.empty() ? std::string("a rank") : fmt::format("{}", fmt::join(late, ", ")),
                what, timeoutS));
        }
        backoff.pause();
    }
}

std::string MpiSession::receive(int source, int tag, const std::string& what) const {
    const auto t0 = std::chrono::steady_clock::now();
    Backoff backoff;
    MPI_Status status;
    for (;;) {
        int flag = 0;
        MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &status);
        if (flag) break;
        if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
            mDeadlineS)
            throw NodeLostError(
                fmt::format("{} {} within {:.0f} s (stopped, hung, or lost its node)", who(source),
                            what, mDeadlineS));
        backoff.pause();
    }
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    std::string bytes(size_t(count), '\0');
    MPI_Recv(bytes.data(), count, MPI_BYTE, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return bytes;
}

void MpiSession::send(const std::string& bytes, int dest, int tag, const std::string& what) const {
    MPI_Request req;
    MPI_Isend(bytes.data(), int(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD, &req);
    std::vector<MPI_Request> reqs{req};
    waitAll(reqs, {dest}, mDeadlineS, what);
}

void MpiSession::abortJob(const std::string& message, int code) const {
    std::fprintf(stderr, "voxwall: error: %s\n", withOptionNames(message).c_str());
    std::fflush(stderr);
    std::fflush(stdout);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; this only keeps [[noreturn]] honest
}

void MpiSession::faultPoint(int64_t frame) const {
    const char* env = std::getenv("VOXWALL_DEBUG_FAULT");
    if (!env) return;
    char kind[16] = {}, when[32] = {};
    int r = -1;
    if (std::sscanf(env, "%15[a-z]:%d:%31s", kind, &r, when) != 3 || r != mRank) return;
    const std::string w = when;
    if (frame < 0 ? w != "start" : w != std::to_string(frame)) return;
    const std::string k = kind;
    if (k == "kill") std::raise(SIGKILL);
    if (k == "stop") std::raise(SIGSTOP);
    if (k == "hang")
        for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

}  // namespace voxwall::cluster
