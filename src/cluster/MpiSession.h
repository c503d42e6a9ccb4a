// MpiSession.h — MPI for one `voxwall` process of an mpirun job: init/finalize, who is who,
// the start-up meetings, polling waits with deadlines, and ending the whole job.
// Private to the cluster module (the only place <mpi.h> is included).
//
// Why polling: Open MPI's blocking calls spin a core while they wait. With more ranks than
// cores (every test and benchmark here) idle ranks would steal the CPU the rendering ranks
// need, so every wait here tests its requests and sleeps in between; and a deadline on every
// wait turns a stopped, hung or lost rank into one error line naming it instead of a hang.
//
// Deadlines: every wait, on every rank, has one (there is no wait without: the deadline is not
// optional). The front-end waits deadline() = $VOXWALL_MPI_DEADLINE seconds (default 15) for
// the nodes; a node waits a little longer for the front-end (3 s more on rank 1, 5 s more on
// the others), so that when a node is lost the front-end, which knows which one, speaks first,
// and when the front-end is lost rank 1 does, once. Start-up (MPI_Init, the meetings) and
// MPI_Finalize wait 5 s more than that. Every exchange goes through rank 0 point to
// point (no collective whose late member nobody can name): rank 0 always knows who is late.
#pragma once

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "voxwall/core/Error.h"

namespace voxwall::cluster {

/// A rank that did not answer in time: the message names it, not the rank that noticed.
class NodeLostError : public RuntimeError {
  public:
    using RuntimeError::RuntimeError;
};

/// What a rank says at a start-up meeting.
struct RankStatus {
    int code = 0;         ///< 0 ok, else an ExitCode
    std::string message;  ///< the error (code != 0)
    bool plain = false;   ///< a usage error: printed as "voxwall: <message>", as without mpirun
    uint64_t manifestHash = 0;
    std::string store;  ///< the store this rank opened (meeting 1)
    int fallbackLevel = 0;
    std::string info;      ///< e.g. the GL renderer
    std::string renderer;  ///< "cpu" or "gl": what this node draws with (meeting 2)
};

struct RankInfo {
    int rank = 0;
    std::string host;
    RankStatus status;
};

/// Sleeps a little longer each time: quick answers stay quick, long waits cost no CPU (20 us,
/// doubling up to 2 ms).
class Backoff {
  public:
    void pause() {
        std::this_thread::sleep_for(std::chrono::microseconds(mUs));
        mUs = std::min(mUs * 2, 2000);
    }

  private:
    int mUs = 20;
};

/// $VOXWALL_MPI_DEADLINE (seconds, > 0), else 15.
double mpiDeadlineS();

class MpiSession {
  public:
    /// MPI_Init_thread (funneled: the loader threads never call MPI), then every rank's host.
    /// Neither may hang: MPI_Init and MPI_Finalize run under a watchdog that ends the process
    /// (exit 5, one line) after the deadline; the host exchange has the deadline.
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;

    /// The MpiSession of this process, if MPI was initialised (guardLaunch).
    static MpiSession* current();

    int rank() const { return mRank; }
    int size() const { return mSize; }
    const std::string& host() const { return mHost; }
    /// "rank 3 (host node07)"
    std::string who(int rank) const;
    std::string who() const { return who(mRank); }
    const std::string& hostOf(int rank) const { return mHosts.at(size_t(rank)); }

    /// How long this rank waits for any one step of its peers (seconds): the front-end
    /// mpiDeadlineS(), a node more (see the file comment).
    double deadline() const { return mDeadlineS; }

    /// A start-up meeting: every rank sends its status to rank 0, which decides (verdict),
    /// prints the one error line if there is one, and only then sends every rank the table:
    /// so no rank can exit with the error before the line is out. A rank that does not come
    /// ends the job (abortJob, exit 5) with a line naming it.
    std::vector<RankInfo> meet(const RankStatus& mine);
    int meetings() const { return mMeetings; }
    /// 0 if every rank is fine and all read the same store; else the first failing rank's
    /// code (4 for a different store). The same on every rank.
    int verdict(const std::vector<RankInfo>& all) const;

    /// Waits for all requests, sleeping between tests. After timeoutS, NodeLostError naming
    /// the ranks (owner[i]) whose request is still pending.
    void waitAll(std::vector<MPI_Request>& requests, const std::vector<int>& owner, double timeoutS,
                 const std::string& what) const;
    /// Waits (deadline()) for a message from `source` with `tag` and receives it (any size).
    std::string receive(int source, int tag, const std::string& what) const;
    /// Sends bytes to `dest`, polling until sent (deadline()).
    void send(const std::string& bytes, int dest, int tag, const std::string& what) const;

    /// Prints "voxwall: error: <message>" and ends every rank (MPI_Abort with `code`).
    [[noreturn]] void abortJob(const std::string& message, int code) const;

    /// The fault tests' hook, $VOXWALL_DEBUG_FAULT = KIND:RANK:WHEN: on that rank, at frame
    /// WHEN (or `start`: before the first start-up meeting), KIND `kill` raises SIGKILL, `stop`
    /// SIGSTOP, `hang` stops answering (sleeps forever). frame -1: the start-up point.
    void faultPoint(int64_t frame) const;

  private:
    std::string verdictLine(const std::vector<RankInfo>& all) const;
    /// Rank 0 receives n bytes from every node into all[r * n] (its own from mine); a node
    /// sends mine to rank 0.
    void gatherAtRoot(const char* mine, size_t n, std::vector<char>& all, int tag,
                      const std::string& what) const;
    /// Rank 0 sends `all` to every node; a node receives it from rank 0.
    void shareFromRoot(std::vector<char>& all, int tag, const std::string& what) const;

    int mRank = 0, mSize = 1;
    std::string mHost;
    std::vector<std::string> mHosts;
    double mDeadlineS = 15, mStartDeadlineS = 20;
    int mMeetings = 0;
};

/// Message tags (all point to point, between rank 0 and one node).
enum MpiTag : int {
    kTagRendered = 11,  ///< node -> 0: drawn, ready, finest level
    kTagTiles = 12,     ///< node -> 0: the frame's tiles
    kTagHost = 13,      ///< node -> 0: its host name; 0 -> node: all of them
    kTagMeet = 14,      ///< node -> 0: its status; 0 -> node: the table
    kTagFrame = 15,     ///< 0 -> node: the frame state
    kTagSwap = 16,      ///< 0 -> node: everyone has drawn (the swap barrier), the reduction
    kTagDone = 17,      ///< node -> 0: tiles written, at the end
};

}  // namespace voxwall::cluster
