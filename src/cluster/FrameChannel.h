// FrameChannel.h — the collective steps of a frame that the front-end and the nodes share, so
// both sides post exactly the same MPI operations in the same order.
#pragma once

#include <climits>
#include <optional>
#include <string>
#include <vector>

#include "MpiSession.h"
#include "NodeNames.h"
#include "SwapBarrier.h"

namespace voxwall::cluster {

class FrameChannel {
  public:
    explicit FrameChannel(MpiSession& mpi) : mMpi(mpi), mBarrier(MPI_COMM_WORLD) {}

    /// Rank 0 passes the state; every rank gets it (two MPI_Ibcast: size, bytes).
    FrameState broadcast(const FrameState* state, std::optional<double> timeoutS);

    /// After drawing: a node says "rendered" to the front-end, the readiness reduction (every
    /// node loaded the next level; the finest level used) and the swap barrier. The front-end
    /// waits with a deadline and names the nodes that did not report.
    struct Report {
        bool ready = true;
        int finest = INT_MAX;
    };
    Report reportAndSwap(int64_t frame, Report mine, std::optional<double> timeoutS);

    /// The end of the job: every rank has written its files.
    void finalBarrier(std::optional<double> timeoutS);

  private:
    MpiSession& mMpi;
    SwapBarrier mBarrier;
};

}  // namespace voxwall::cluster
