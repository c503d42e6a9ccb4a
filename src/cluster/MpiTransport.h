// MpiTransport.h — the front-end's FrameTransport over MPI: broadcast, reduction, swap barrier
// and tile gathering, each with the frame deadline.
#pragma once

#include <optional>

#include "FrameChannel.h"
#include "MpiSession.h"
#include "NodeNames.h"

namespace voxwall::cluster {

class MpiTransport final : public FrameTransport {
  public:
    MpiTransport(MpiSession& mpi, double timeoutS)
        : mMpi(mpi), mChannel(mpi), mTimeoutS(timeoutS) {}

    NodeReport runFrame(const FrameState& state) override;
    FrameTiles collectTiles() override;
    void finish() override;
    int ranks() const override { return mMpi.size(); }

  private:
    MpiSession& mMpi;
    FrameChannel mChannel;
    double mTimeoutS;
    int64_t mFrame = 0;
};

}  // namespace voxwall::cluster
