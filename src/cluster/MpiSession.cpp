// MpiSession.cpp — init, start-up meetings, polling waits, job abort.
#include "MpiSession.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

namespace voxwall::cluster {

namespace {

MpiSession* gSession = nullptr;

/// Fixed-size record for MPI_Allgather (every rank sends the same number of bytes).
struct StatusRecord {
    int32_t code;
    int32_t fallbackLevel;
    uint64_t manifestHash;
    char host[128];
    char message[640];
    char info[256];
};

void copyString(char* dst, size_t n, const std::string& s) {
    const size_t len = std::min(n - 1, s.size());
    std::memcpy(dst, s.data(), len);
    dst[len] = '\0';
}

/// Sleeps a little longer each time: quick answers stay quick, long waits cost no CPU.
class Backoff {
  public:
    void pause() {
        std::this_thread::sleep_for(std::chrono::microseconds(mUs));
        mUs = std::min(mUs * 2, 2000);
    }

  private:
    int mUs = 20;
};

}  // namespace

MpiSession::MpiSession() {
    int provided = 0;
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        throw RuntimeError("MPI_Init_thread failed");
    MPI_Comm_rank(MPI_COMM_WORLD, &mRank);
    MPI_Comm_size(MPI_COMM_WORLD, &mSize);
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int len = 0;
    MPI_Get_processor_name(name, &len);
    mHost.assign(name, size_t(len));
    // Every rank's host, so that any message can name the rank it is about.
    std::vector<char> all(size_t(mSize) * MPI_MAX_PROCESSOR_NAME, '\0');
    std::vector<char> mine(MPI_MAX_PROCESSOR_NAME, '\0');
    std::memcpy(mine.data(), name, size_t(len));
    MPI_Allgather(mine.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, all.data(), MPI_MAX_PROCESSOR_NAME,
                  MPI_CHAR, MPI_COMM_WORLD);
    for (int r = 0; r < mSize; ++r) mHosts.emplace_back(&all[size_t(r) * MPI_MAX_PROCESSOR_NAME]);
    gSession = this;
}

MpiSession::~MpiSession() {
    gSession = nullptr;
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
}

MpiSession* MpiSession::current() {
    return gSession;
}

std::string MpiSession::who(int rank) const {
    return fmt::format("rank {} (host {})", rank,
                       rank >= 0 && rank < mSize ? mHosts[size_t(rank)] : "?");
}

std::vector<RankInfo> MpiSession::meet(const RankStatus& s) {
    StatusRecord mine{};
    mine.code = s.code;
    mine.fallbackLevel = s.fallbackLevel;
    mine.manifestHash = s.manifestHash;
    copyString(mine.host, sizeof mine.host, mHost);
    copyString(mine.message, sizeof mine.message, s.message);
    copyString(mine.info, sizeof mine.info, s.info);
    std::vector<StatusRecord> all(static_cast<size_t>(mSize));
    MPI_Request req;
    MPI_Iallgather(&mine, sizeof mine, MPI_BYTE, all.data(), sizeof mine, MPI_BYTE, MPI_COMM_WORLD,
                   &req);
    std::vector<MPI_Request> reqs{req};
    waitAll(reqs, {-1}, std::nullopt, "start-up");
    ++mMeetings;
    std::vector<RankInfo> out;
    for (int r = 0; r < mSize; ++r) {
        const auto& rec = all[size_t(r)];
        out.push_back(
            {r, rec.host, {rec.code, rec.message, rec.manifestHash, rec.fallbackLevel, rec.info}});
    }
    return out;
}

int MpiSession::verdict(const std::vector<RankInfo>& all) const {
    for (const auto& r : all)
        if (r.status.code != 0) {
            if (mRank == 0)
                std::fprintf(stderr, "voxwall: error: %s: %s\n", who(r.rank).c_str(),
                             r.status.message.c_str());
            return r.status.code;
        }
    return 0;
}

void MpiSession::waitAll(std::vector<MPI_Request>& requests, const std::vector<int>& owner,
                         std::optional<double> timeoutS, const std::string& what) const {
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
        if (timeoutS &&
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
                *timeoutS) {
            std::vector<std::string> late;
            for (size_t i = 0; i < requests.size(); ++i)
                if (requests[i] != MPI_REQUEST_NULL && i < owner.size() && owner[i] >= 0)
                    late.push_back(who(owner[i]));
            throw NodeLostError(fmt::format(
                "{} {} within {:.0f} s (hung, or lost its node)",
                late.empty() ? "the render nodes" : fmt::format("{}", fmt::join(late, ", ")), what,
                *timeoutS));
        }
        backoff.pause();
    }
}

std::string MpiSession::receive(int source, int tag, std::optional<double> timeoutS,
                                const std::string& what) const {
    const auto t0 = std::chrono::steady_clock::now();
    Backoff backoff;
    MPI_Status status;
    for (;;) {
        int flag = 0;
        MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &status);
        if (flag) break;
        if (timeoutS &&
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
                *timeoutS)
            throw NodeLostError(fmt::format("{} {} within {:.0f} s (hung, or lost its node)",
                                            who(source), what, *timeoutS));
        backoff.pause();
    }
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    std::string bytes(size_t(count), '\0');
    MPI_Recv(bytes.data(), count, MPI_BYTE, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return bytes;
}

void MpiSession::send(const std::string& bytes, int dest, int tag) const {
    MPI_Request req;
    MPI_Isend(bytes.data(), int(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD, &req);
    std::vector<MPI_Request> reqs{req};
    waitAll(reqs, {dest}, std::nullopt, "send");
}

void MpiSession::abortJob(const std::string& message, int code) const {
    std::fprintf(stderr, "voxwall: error: %s\n", message.c_str());
    std::fflush(stderr);
    std::fflush(stdout);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; this only keeps [[noreturn]] honest
}

}  // namespace voxwall::cluster
