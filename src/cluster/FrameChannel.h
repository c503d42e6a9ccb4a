// FrameChannel.h — the steps of a frame that the front-end and the nodes share, so both sides
// post matching MPI operations in the same order. Every step is point to point between rank 0
// and each node, with the MPI job's deadline on both sides (MpiSession.h).
#pragma once

#include <climits>
#include <string>
#include <vector>

#include "MpiSession.h"
#include "NodeNames.h"
#include "SwapBarrier.h"

namespace voxwall::cluster {

class FrameChannel {
  public:
    explicit FrameChannel(MpiSession& mpi) : mMpi(mpi), mBarrier(mpi) {}

    /// Rank 0 passes the state and sends it to every node; a node gets it.
    FrameState broadcast(const FrameState* state);

    /// After drawing: the swap barrier, with the readiness reduction (every node loaded the
    /// next level; the finest level used). Rank 0 names the nodes that did not report.
    struct Report {
        bool ready = true;
        int finest = INT_MAX;
    };
    Report reportAndSwap(int64_t frame, Report mine);

    /// The end of the job: every rank has written its files.
    void finalBarrier();

  private:
    MpiSession& mMpi;
    SwapBarrier mBarrier;
    int64_t mNext = 0;  ///< a node: the frame it waits for
};

}  // namespace voxwall::cluster
