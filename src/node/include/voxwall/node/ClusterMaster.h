// voxwall/node/ClusterMaster.h — the front-end (rank 0): the frame loop over a camera path, the
// refinement clock, the mosaic and stats. The master side of the OSPRay-style split (ClusterWorker
// is the other); it talks to the nodes only through a FrameTransport.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/node/CameraPath.h"
#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/RenderRequest.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::node {

class ClusterMaster {
  public:
    /// fallbackLevel: the nodes' fallback texture level; gl: what the nodes render with;
    /// renderer: "cpu" or "gl".
    ClusterMaster(const RenderRequest& request, const store::Manifest& manifest,
                  FrameTransport& transport, int fallbackLevel, std::string gl,
                  std::string renderer);

    /// Renders the camera path (or one still frame), writes the outputs, prints the summary.
    int run();

    /// Extra top-level stats (ranks, tile assignment), merged into stats.json.
    nlohmann::json extraStats;

  private:
    const RenderRequest& mRequest;
    const store::Manifest& mManifest;
    FrameTransport& mTransport;
    int mFallbackLevel;
    std::string mGl, mRenderer;
};

}  // namespace voxwall::node
