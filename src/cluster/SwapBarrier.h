// SwapBarrier.h — the paper's barrier before the buffer swap (section 5.2): no node presents a
// frame before every node has drawn it, so all tiles change wavelet level in the same frame.
// Non-blocking (MPI_Ibarrier) so the front-end can wait on it with a deadline.
#pragma once

#include <mpi.h>

namespace voxwall::cluster {

class SwapBarrier {
  public:
    explicit SwapBarrier(MPI_Comm comm) : mComm(comm) {}
    /// Arrives at the barrier; the request completes once every rank has arrived.
    MPI_Request arrive() const {
        MPI_Request r;
        MPI_Ibarrier(mComm, &r);
        return r;
    }

  private:
    MPI_Comm mComm;
};

}  // namespace voxwall::cluster
