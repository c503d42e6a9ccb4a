// SwapBarrier.h — the paper's barrier before the buffer swap (section 5.2): no node presents a
// frame before every node has drawn it, so all tiles change wavelet level in the same frame.
// It goes through rank 0, point to point (each node: "drawn" to rank 0; rank 0, once all have
// said so: "swap" to each), not MPI_Ibarrier: a collective cannot tell who is missing, rank 0
// can, and names the node. The notes carry the readiness reduction (MIN) along.
#pragma once

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <string>
#include <vector>

#include "MpiSession.h"

namespace voxwall::cluster {

class SwapBarrier {
  public:
    /// What each rank brings to the barrier; the answer is the minimum of ready and finest.
    struct Note {
        int64_t frame = 0;
        int64_t ready = 1;
        int64_t finest = INT_MAX;
    };

    explicit SwapBarrier(MpiSession& mpi) : mMpi(mpi) {}

    /// Every rank arrives with its note (a node sends it with `tag`) and returns once all have
    /// arrived. Deadlines: rank 0 names the nodes that did not arrive ("<who> <waitingFor>"),
    /// a node names rank 0 ("<rank 0> did not release <step>").
    Note arrive(int tag, Note mine, const std::string& waitingFor, const std::string& step) const {
        const int n = mMpi.size();
        std::vector<MPI_Request> reqs;
        std::vector<int> owner;
        if (mMpi.rank() != 0) {
            Note answer;
            reqs.resize(2);
            MPI_Isend(&mine, sizeof mine, MPI_BYTE, 0, tag, MPI_COMM_WORLD, &reqs[0]);
            MPI_Irecv(&answer, sizeof answer, MPI_BYTE, 0, kTagSwap, MPI_COMM_WORLD, &reqs[1]);
            mMpi.waitAll(reqs, {0, 0}, mMpi.deadline(), "did not release " + step);
            return answer;
        }
        std::vector<Note> notes(static_cast<size_t>(n));
        for (int r = 1; r < n; ++r) {
            reqs.emplace_back();
            MPI_Irecv(&notes[size_t(r)], sizeof(Note), MPI_BYTE, r, tag, MPI_COMM_WORLD,
                      &reqs.back());
            owner.push_back(r);
        }
        mMpi.waitAll(reqs, owner, mMpi.deadline(), waitingFor);
        Note all = mine;
        for (int r = 1; r < n; ++r) {
            all.ready = std::min(all.ready, notes[size_t(r)].ready);
            all.finest = std::min(all.finest, notes[size_t(r)].finest);
        }
        reqs.clear();
        for (int r = 1; r < n; ++r) {
            reqs.emplace_back();
            MPI_Isend(&all, sizeof all, MPI_BYTE, r, kTagSwap, MPI_COMM_WORLD, &reqs.back());
        }
        mMpi.waitAll(reqs, owner, mMpi.deadline(), "did not take the end of " + step);
        return all;
    }

  private:
    MpiSession& mMpi;
};

}  // namespace voxwall::cluster
