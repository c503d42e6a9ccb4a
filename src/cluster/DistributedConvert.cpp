// DistributedConvert.cpp — the convert in shares over the ranks of an MPI job (see the header).
#include "voxwall/cluster/DistributedConvert.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "MpiSession.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/core/Progress.h"
#include "voxwall/store/StoreOutput.h"

namespace voxwall::cluster {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// Message tags of the convert (all point to point, between rank 0 and one rank).
enum ConvertTag : int {
    kTagProgress = 31,  ///< rank -> 0: input bytes of a layer it has coded (8 bytes)
    kTagPart = 32,      ///< rank -> 0: its share's part (JSON)
    kTagError = 33,     ///< rank -> 0: "<exit code> <message>"
    kTagBeat = 34,      ///< 0 -> rank: rank 0 is still working
    kTagDone = 35,      ///< 0 -> rank: the store is in place
};

/// An error another rank sent rank 0: its message already names the rank.
class ShareError : public Error {
  public:
    ShareError(const std::string& message, int code) : Error(message), mCode(code) {}
    int exitCode() const noexcept override { return mCode; }

  private:
    int mCode;
};

std::string u64Bytes(uint64_t v) {
    std::string s(8, '\0');
    std::memcpy(s.data(), &v, 8);
    return s;
}

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// After rank 0 is gone without having committed (killed with the job), removes what the job
// left in STORE.partial: a process of its own session (mpirun's kills do not reach it) that
// waits on a pipe whose only writer is rank 0; 'c' on it means committed. It removes only a
// store's own files (as StoreOutput does), then the marker and the folders.
class Janitor {
  public:
    explicit Janitor(const fs::path& partial) {
        int fds[2];
        if (::pipe2(fds, O_CLOEXEC) != 0) return;
        const std::string script =
            "read -r x <&3; [ \"$x\" = c ] && exit 0; d=\"$1\"; rm -f -- \"$d/manifest.json\" "
            "\"$d\"/manifest.json.tmp-* \"$d\"/bricks/*.vxb \"$d\"/bricks/*.vxs "
            "\"$d\"/bricks/*.vxi \"$d\"/bricks/*.vx[bsi].tmp-*; rmdir -- \"$d/bricks\" "
            "2>/dev/null; rm -f -- \"$d/.voxwall-convert\"; rmdir -- \"$d\" 2>/dev/null; exit 0";
        const std::string dir = partial.string();
        const pid_t pid = ::fork();
        if (pid == 0) {
            // Only async-signal-safe calls until exec: a new session, fd 3 the pipe, no output.
            ::setsid();
            const int null = ::open("/dev/null", O_RDWR);
            ::dup2(null, 0);
            ::dup2(null, 1);
            ::dup2(null, 2);
            ::dup2(fds[0], 3);
            const char* argv[] = {"/bin/sh",         "-c",        script.c_str(),
                                  "voxwall-janitor", dir.c_str(), nullptr};
            ::execv("/bin/sh", const_cast<char* const*>(argv));
            ::_exit(127);
        }
        ::close(fds[0]);
        if (pid > 0)
            mWrite = fds[1];
        else
            ::close(fds[1]);
    }
    ~Janitor() {
        if (mWrite >= 0) ::close(mWrite);
    }
    Janitor(const Janitor&) = delete;
    Janitor& operator=(const Janitor&) = delete;
    /// The store is in place: the janitor exits without touching anything.
    void committed() {
        if (mWrite >= 0 && ::write(mWrite, "c\n", 2) == 2) {
            ::close(mWrite);
            mWrite = -1;
        }
    }

  private:
    int mWrite = -1;
};

// Rank 0's side: its own share, the others' progress and parts, the merge and the commit.
class Coordinator {
  public:
    Coordinator(MpiSession& mpi, const ConvertRequest& req, uint64_t totalBytes)
        : mMpi(mpi),
          mReq(req),
          mParts(size_t(mpi.size())),
          mHeard(size_t(mpi.size()), Clock::now()),
          mProgress("convert", totalBytes, req.options.quiet) {}

    // Receives what the other ranks sent (progress, parts, errors) and checks that each one
    // that has not finished was heard from within the deadline; tells them rank 0 is alive.
    void poll() {
        for (;;) {
            int flag = 0;
            MPI_Status st;
            MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
            if (!flag) break;
            int count = 0;
            MPI_Get_count(&st, MPI_BYTE, &count);
            std::string bytes(size_t(count), '\0');
            MPI_Recv(bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE);
            const int r = st.MPI_SOURCE;
            mHeard[size_t(r)] = Clock::now();
            if (st.MPI_TAG == kTagProgress && bytes.size() == 8) {
                uint64_t n = 0;
                std::memcpy(&n, bytes.data(), 8);
                mProgress.advance(n);
            } else if (st.MPI_TAG == kTagPart) {
                // Through the bounded reader as every JSON: a part lists a share's shards and
                // planes, within what a manifest may hold.
                mParts[size_t(r)] = store::SharePart::fromJson(
                    parseJson(bytes, fmt::format("rank {}'s part", r), kJsonManifest));
            } else if (st.MPI_TAG == kTagError) {
                const size_t space = bytes.find(' ');
                const int code = std::atoi(bytes.substr(0, space).c_str());
                throw ShareError(bytes.substr(space + 1), code > 0 ? code : kExitInternal);
            }
        }
        for (int r = 1; r < mMpi.size(); ++r)
            if (!mParts[size_t(r)] && secondsSince(mHeard[size_t(r)]) > mMpi.deadline())
                throw NodeLostError(fmt::format(
                    "{} sent no progress within {:.0f} s (stopped, hung, or lost its node)",
                    mMpi.who(r), mMpi.deadline()));
        if (secondsSince(mLastBeat) > 0.5) {
            for (int r = 1; r < mMpi.size(); ++r)
                mMpi.send(std::string(1, 'b'), r, kTagBeat, "beat");
            mLastBeat = Clock::now();
        }
    }

    int run(io::VolumeReader& reader, store::Manifest m, store::StoreOutput& output,
            Janitor& janitor) {
        const auto t0 = Clock::now();
        store::ConvertOptions opt = mReq.options;
        opt.quiet = true;
        uint64_t done = 0;
        opt.onLayer = [&](uint64_t share, uint64_t) {
            mProgress.advance(share - done);
            done = share;
            poll();
        };
        mParts[0] = store::convertShare(reader, m, output.dir(), opt, {0, mMpi.size()});
        for (Backoff backoff;;) {
            poll();
            bool all = true;
            for (const auto& p : mParts) all = all && p.has_value();
            if (all) break;
            backoff.pause();
        }
        std::vector<store::SharePart> parts;
        for (auto& p : mParts) parts.push_back(std::move(*p));
        store::finishShares(m, output.dir(), opt, parts, [&] { poll(); });
        mProgress.finish();
        m.saveAtomic(output.dir());
        output.commit();
        janitor.committed();
        for (int r = 1; r < mMpi.size(); ++r) mMpi.send("done", r, kTagDone, "done");
        if (mReq.report) mReq.report(m, secondsSince(t0));
        return 0;
    }

  private:
    MpiSession& mMpi;
    const ConvertRequest& mReq;
    std::vector<std::optional<store::SharePart>> mParts;
    std::vector<Clock::time_point> mHeard;
    Clock::time_point mLastBeat{};
    Progress mProgress;
};

// Ranks 1..N-1: their share, progress after each layer, the part, then rank 0's commit.
int runShare(MpiSession& mpi, const ConvertRequest& req, io::VolumeReader& reader,
             const store::Manifest& m, const fs::path& partial) {
    store::ConvertOptions opt = req.options;
    opt.quiet = true;
    uint64_t done = 0;
    int64_t layers = 0;
    opt.onLayer = [&](uint64_t share, uint64_t) {
        mpi.send(u64Bytes(share - done), 0, kTagProgress, "progress");
        done = share;
        mpi.faultPoint(++layers);
    };
    try {
        const store::SharePart part =
            store::convertShare(reader, m, partial, opt, {mpi.rank(), mpi.size()});
        // Rank 0 takes it between its own layers: wait as long as a few of them.
        const std::string bytes = part.toJson().dump();
        MPI_Request sent;
        MPI_Isend(bytes.data(), int(bytes.size()), MPI_BYTE, 0, kTagPart, MPI_COMM_WORLD, &sent);
        std::vector<MPI_Request> reqs{sent};
        mpi.waitAll(reqs, {0}, 4 * mpi.deadline(), "did not take this rank's part");
    } catch (const NodeLostError&) {
        throw;
    } catch (const Error& e) {
        mpi.send(fmt::format("{} {}: {}", e.exitCode(), mpi.who(), e.what()), 0, kTagError,
                 "error");
        // Rank 0 removes the folder and ends the job; if it cannot, this rank does.
        std::this_thread::sleep_for(std::chrono::duration<double>(mpi.deadline()));
        throw;
    }
    // Rank 0 merges, makes the levels above and commits: it says so, and beats meanwhile.
    auto heard = Clock::now();
    for (;;) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (flag) {
            int count = 0;
            MPI_Get_count(&st, MPI_BYTE, &count);
            std::string bytes(size_t(count), '\0');
            MPI_Recv(bytes.data(), count, MPI_BYTE, 0, st.MPI_TAG, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE);
            if (st.MPI_TAG == kTagDone) return 0;
            heard = Clock::now();
            continue;
        }
        if (secondsSince(heard) > mpi.deadline())
            throw NodeLostError(
                fmt::format("{} sent nothing within {:.0f} s (stopped, hung, or lost its node)",
                            mpi.who(0), mpi.deadline()));
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
}

}  // namespace

int runDistributedConvert(const ConvertRequest& req) {
    MpiSession* mpi = MpiSession::current();
    if (!mpi || mpi->size() == 1) {
        auto reader = req.openInput();
        store::ConvertStats stats;
        const auto m = store::convertVolume(*reader, req.store, req.options, &stats);
        if (req.report) req.report(m, stats.seconds);
        return 0;
    }
    // Meeting 1: every rank opened the input and planned the same store.
    RankStatus status;
    std::unique_ptr<io::VolumeReader> reader;
    store::Manifest m;
    try {
        reader = req.openInput();
        m = store::planConvert(*reader, req.options);
        status.manifestHash = std::hash<std::string>{}(m.toJson().dump());
        status.store = req.store.string();
    } catch (const Error& e) {
        status.code = e.exitCode();
        status.message = e.what();
    }
    if (const int rc = mpi->verdict(mpi->meet(status))) return rc;
    // Meeting 2: rank 0 made STORE.partial (or says why not).
    const fs::path partial = fs::path(req.store.string() + ".partial");
    std::optional<store::StoreOutput> output;
    std::optional<Janitor> janitor;
    RankStatus made;
    if (mpi->rank() == 0) {
        try {
            output.emplace(req.store, req.options.force);
            janitor.emplace(output->dir());
        } catch (const Error& e) {
            made.code = e.exitCode();
            made.message = e.what();
        }
    }
    if (const int rc = mpi->verdict(mpi->meet(made))) return rc;
    if (mpi->rank() != 0) return runShare(*mpi, req, *reader, m, partial);
    // A share is a run of whole shards (one writer a file): ranks past the shard count idle.
    if (const int64_t shards = store::shareShards(m, {0, 1}).end; shards < mpi->size())
        spdlog::warn("convert: {} ranks for {} shard{}: {} of them have nothing to code",
                     mpi->size(), shards, shards == 1 ? "" : "s", mpi->size() - shards);
    try {
        Coordinator c(*mpi, req, reader->info().totalBytes());
        return c.run(*reader, m, *output, *janitor);
    } catch (const Error& e) {
        output.reset();  // removes STORE.partial before the job ends
        // A rank's own error names it already; a lost rank's names the lost one.
        const bool named = dynamic_cast<const ShareError*>(&e) != nullptr;
        const bool lost = dynamic_cast<const NodeLostError*>(&e) != nullptr;
        mpi->abortJob(named  ? std::string(e.what())
                      : lost ? fmt::format("{}; ending the job", e.what())
                             : fmt::format("{}: {}", mpi->who(), e.what()),
                      e.exitCode());
    }
}

}  // namespace voxwall::cluster
