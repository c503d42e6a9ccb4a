// MpiSession.h — MPI for one `voxwall` process of an mpirun job: init/finalize, who is who,
// the collective start-up checks, polling waits with deadlines, and ending the whole job.
// Private to the cluster module (the only place <mpi.h> is included).
//
// Why polling: Open MPI's blocking calls spin a core while they wait. With more ranks than
// cores (every test and benchmark here) idle ranks would steal the CPU the rendering ranks
// need, so every wait here tests its requests and sleeps in between; and a deadline on the
// front-end's waits turns a hung node into an error instead of a hang.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/core/Error.h"

namespace voxwall::cluster {

/// A node that did not answer in time: the message names it, not the rank that noticed.
class NodeLostError : public RuntimeError {
  public:
    using RuntimeError::RuntimeError;
};

/// What a rank says at a start-up meeting.
struct RankStatus {
    int code = 0;         ///< 0 ok, else an ExitCode
    std::string message;  ///< the error (code != 0)
    uint64_t manifestHash = 0;
    int fallbackLevel = 0;
    std::string info;  ///< e.g. the GL renderer
};

struct RankInfo {
    int rank = 0;
    std::string host;
    RankStatus status;
};

class MpiSession {
  public:
    /// MPI_Init_thread (funneled: the loader threads never call MPI).
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;

    /// The session of this process, if MPI was initialised (guardLaunch).
    static MpiSession* current();

    int rank() const { return mRank; }
    int size() const { return mSize; }
    const std::string& host() const { return mHost; }
    /// "rank 3 (host node07)"
    std::string who(int rank) const;
    std::string who() const { return who(mRank); }
    const std::string& hostOf(int rank) const { return mHosts.at(size_t(rank)); }

    /// Every rank states its status; every rank gets all of them (MPI_Allgather).
    std::vector<RankInfo> meet(const RankStatus& mine);
    int meetings() const { return mMeetings; }
    /// After a meeting: 0 if all are fine; else rank 0 prints one line naming the first failing
    /// rank and host, and every rank returns that rank's code (all ranks agree, so all exit
    /// cleanly, none hangs).
    int verdict(const std::vector<RankInfo>& all) const;

    /// Waits for all requests, sleeping between tests. With a deadline (seconds), NodeLostError
    /// naming the ranks whose request (owner[i], -1 for a collective) is still pending.
    void waitAll(std::vector<MPI_Request>& requests, const std::vector<int>& owner,
                 std::optional<double> timeoutS, const std::string& what) const;
    /// Waits for a message from `source` with `tag` and receives it (any size).
    std::string receive(int source, int tag, std::optional<double> timeoutS,
                        const std::string& what) const;
    /// Sends bytes to `dest`, polling until sent.
    void send(const std::string& bytes, int dest, int tag) const;

    /// Prints "voxwall: error: <message>" and ends every rank (MPI_Abort with `code`).
    [[noreturn]] void abortJob(const std::string& message, int code) const;

  private:
    int mRank = 0, mSize = 1;
    std::string mHost;
    std::vector<std::string> mHosts;
    int mMeetings = 0;
};

/// Message tags.
enum MpiTag : int { kTagRendered = 11, kTagTiles = 12 };

}  // namespace voxwall::cluster
