// FrameChannel.cpp — the per-frame MPI operations, non-blocking with polling waits.
#include "FrameChannel.h"

#include <fmt/format.h>

namespace voxwall::cluster {

FrameState FrameChannel::broadcast(const FrameState* state) {
    if (mMpi.rank() != 0) {
        const std::string bytes =
            mMpi.receive(0, kTagFrame, fmt::format("did not send frame {}", mNext));
        FrameState s = FrameState::parse(bytes);
        mNext = s.frame + 1;
        return s;
    }
    const std::string bytes = state->serialize();
    std::vector<MPI_Request> reqs;
    std::vector<int> owner;
    for (int r = 1; r < mMpi.size(); ++r) {
        reqs.emplace_back();
        MPI_Isend(bytes.data(), int(bytes.size()), MPI_BYTE, r, kTagFrame, MPI_COMM_WORLD,
                  &reqs.back());
        owner.push_back(r);
    }
    mMpi.waitAll(reqs, owner, mMpi.deadline(),
                 fmt::format("did not take the state of frame {}", state->frame));
    return *state;
}

FrameChannel::Report FrameChannel::reportAndSwap(int64_t frame, Report mine) {
    const auto all = mBarrier.arrive(kTagRendered, {frame, mine.ready ? 1 : 0, mine.finest},
                                     fmt::format("did not finish frame {}", frame),
                                     fmt::format("the swap barrier of frame {}", frame));
    return {all.ready != 0, int(all.finest)};
}

void FrameChannel::finalBarrier() {
    mBarrier.arrive(kTagDone, {}, "did not finish writing its tiles", "the final barrier");
}

}  // namespace voxwall::cluster
