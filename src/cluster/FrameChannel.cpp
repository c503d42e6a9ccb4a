// FrameChannel.cpp — the per-frame MPI operations, non-blocking with polling waits.
#include "FrameChannel.h"

#include <fmt/format.h>

namespace voxwall::cluster {

FrameState FrameChannel::broadcast(const FrameState* state, std::optional<double> timeoutS) {
    std::string bytes = state ? state->serialize() : std::string();
    uint64_t size = bytes.size();
    MPI_Request r;
    MPI_Ibcast(&size, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &r);
    std::vector<MPI_Request> reqs{r};
    mMpi.waitAll(reqs, {-1}, timeoutS, "did not take the frame state");
    bytes.resize(size);
    MPI_Ibcast(bytes.data(), int(size), MPI_BYTE, 0, MPI_COMM_WORLD, &reqs[0]);
    mMpi.waitAll(reqs, {-1}, timeoutS, "did not take the frame state");
    return state ? *state : FrameState::parse(bytes);
}

FrameChannel::Report FrameChannel::reportAndSwap(int64_t frame, Report mine,
                                                 std::optional<double> timeoutS) {
    std::vector<MPI_Request> reqs;
    std::vector<int> owner;
    // The "rendered" notes tell the front-end which node is missing if the frame stalls: the
    // reduction and the barrier alone would only say that someone is.
    std::vector<int64_t> notes(size_t(mMpi.size()), frame);
    if (mMpi.rank() == 0) {
        for (int r = 1; r < mMpi.size(); ++r) {
            reqs.emplace_back();
            MPI_Irecv(&notes[size_t(r)], 1, MPI_INT64_T, r, kTagRendered, MPI_COMM_WORLD,
                      &reqs.back());
            owner.push_back(r);
        }
    } else {
        reqs.emplace_back();
        MPI_Isend(&notes[0], 1, MPI_INT64_T, 0, kTagRendered, MPI_COMM_WORLD, &reqs.back());
        owner.push_back(0);
    }
    int in[2] = {mine.ready ? 1 : 0, mine.finest}, out[2] = {0, 0};
    reqs.emplace_back();
    MPI_Iallreduce(in, out, 2, MPI_INT, MPI_MIN, MPI_COMM_WORLD, &reqs.back());
    owner.push_back(-1);
    reqs.push_back(mBarrier.arrive());
    owner.push_back(-1);
    mMpi.waitAll(reqs, owner, timeoutS, fmt::format("did not finish frame {}", frame));
    return {out[0] != 0, out[1]};
}

void FrameChannel::finalBarrier(std::optional<double> timeoutS) {
    std::vector<MPI_Request> reqs{mBarrier.arrive()};
    mMpi.waitAll(reqs, {-1}, timeoutS, "did not finish writing its tiles");
}

}  // namespace voxwall::cluster
