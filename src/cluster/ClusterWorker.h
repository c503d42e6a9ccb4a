// ClusterWorker.h — a render node (ranks 1..N-1): receives frame states, draws its tiles with a
// NodeRenderer, reports readiness, meets the swap barrier, presents (sends its downscaled tiles
// to the front-end). The worker side of the OSPRay-style split (ClusterMaster is the other).
#pragma once

#include "MpiSession.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/cluster/NodeRenderer.h"

namespace voxwall::cluster {

class ClusterWorker {
  public:
    ClusterWorker(MpiSession& mpi, NodeRenderer& node, const RenderRequest& request);
    /// Runs frames until the front-end says quit; returns 0. Throws on errors (the caller
    /// aborts the job with the message).
    int run();

  private:
    MpiSession& mMpi;
    NodeRenderer& mNode;
    const RenderRequest& mRequest;
};

}  // namespace voxwall::cluster
