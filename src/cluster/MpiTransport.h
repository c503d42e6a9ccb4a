// MpiTransport.h — the front-end's FrameTransport over MPI: broadcast, reduction, swap barrier
// and tile gathering, each with the MPI job's deadline.
#pragma once

#include "FrameChannel.h"
#include "MpiSession.h"
#include "NodeNames.h"

namespace voxwall::cluster {

class MpiTransport final : public FrameTransport {
  public:
    explicit MpiTransport(MpiSession& mpi) : mMpi(mpi), mChannel(mpi) {}

    NodeReport runFrame(const FrameState& state) override;
    FrameTiles collectTiles() override;
    void finish() override;
    int ranks() const override { return mMpi.size(); }

  private:
    MpiSession& mMpi;
    FrameChannel mChannel;
    int64_t mFrame = 0;
};

}  // namespace voxwall::cluster
