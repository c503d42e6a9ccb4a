// ClusterWorker.h — a render node (ranks 1..N-1): receives frame states, draws its tiles with a
// NodeRenderer, reports readiness, meets the swap barrier, presents (sends its downscaled tiles
// to the front-end, and with windows draws them there, swapping after the barrier). The worker
// side of the OSPRay-style split (the front-end over MpiTransport, RenderLoop or the app's
// viewer, is the other; startCluster makes the worker after the start-up meetings).
#pragma once

#include "MpiSession.h"
#include "NodeNames.h"
#include "NodeWindows.h"
#include "voxwall/cluster/ClusterRender.h"

namespace voxwall::cluster {

class ClusterWorker {
  public:
    /// windows: the node's tile windows (`voxwall view`), or null (headless `render`).
    ClusterWorker(MpiSession& mpi, NodeRenderer& node, const RenderRequest& request,
                  NodeWindows* windows = nullptr);
    /// Runs frames until the front-end says quit; returns 0. Throws on errors (the caller
    /// aborts the job with the message).
    int run();

  private:
    MpiSession& mMpi;
    NodeRenderer& mNode;
    const RenderRequest& mRequest;
    NodeWindows* mWindows;
};

}  // namespace voxwall::cluster
