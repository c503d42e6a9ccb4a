// ClusterWorker.h — a render node (ranks 1..N-1): receives frame states, draws its tiles with a
// NodeRenderer, reports readiness, meets the swap barrier, presents (sends its downscaled tiles
// to the front-end, and with windows draws them there, swapping after the barrier). The worker
// side of the OSPRay-style split (ClusterMaster or the viewer's ClusterViewer is the other).
#pragma once

#include "MpiSession.h"
#include "NodeWindows.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/node/NodeRenderer.h"

namespace voxwall::cluster {

class ClusterWorker {
  public:
    /// windows: the node's tile windows (`voxwall view`), or null (headless `render`).
    ClusterWorker(MpiSession& mpi, node::NodeRenderer& node, const node::RenderRequest& request,
                  NodeWindows* windows = nullptr);
    /// Runs frames until the front-end says quit; returns 0. Throws on errors (the caller
    /// aborts the job with the message).
    int run();

  private:
    MpiSession& mMpi;
    node::NodeRenderer& mNode;
    const node::RenderRequest& mRequest;
    NodeWindows* mWindows;
};

}  // namespace voxwall::cluster
