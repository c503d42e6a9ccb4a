// voxwall/node/RenderLoop.h — the render loop of `voxwall render` and `demo`, the front-end of
// one process as of rank 0 under mpirun: the frame loop over a camera path (or one still frame
// that waits for its loads), the refinement clock, the mosaics, and the one output writer: tile
// PNGs (the nodes write theirs), wall.png, levels.png, stats.json, tf.json and the summary. It
// talks to the nodes only through a FrameTransport, so one process and mpirun write the same
// outputs.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/display/WallMosaic.h"
#include "voxwall/node/CameraPath.h"
#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/Job.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::node {

/// What a render did, for the summary line (and the demo).
struct RenderSummary {
    int tilesRendered = 0, tilesWithData = 0, ranks = 1;
    int64_t frames = 0;
    double meanRenderMs = 0, meanFrameMs = 0, totalMs = 0;
    int tileWidth = 0, tileHeight = 0;  ///< of the first tile drawn
    std::string method, mode, renderer, gl;
    /// The store's interpretation and the channels shown, e.g. "multichannel: 0 dapi, 1 gfp
    /// (additive)" or "rgb"; empty for a grey store.
    std::string channels;
    std::filesystem::path wallPng, levelsPng, statsJson, framesDir, tilesDir;
};

/// The one summary of `voxwall render`, one process or mpirun alike.
void printSummary(const RenderSummary& s, const std::string& wallName);

class RenderLoop {
  public:
    /// nodes: what the front-end learnt at start-up (fallback level, renderer, assignment).
    /// request must outlive the loop.
    RenderLoop(const RenderRequest& request, const store::Manifest& manifest,
               FrameTransport& transport, NodesInfo nodes);

    /// Renders the camera path (or one still frame), writes the outputs, prints the summary
    /// unless quiet.
    RenderSummary run(bool quiet = false);

    /// Extra top-level stats (ranks, tile assignment), merged into stats.json.
    nlohmann::json extraStats;

  private:
    struct Loop;
    void makeFolders(bool scripted) const;
    /// After a camera path's first frame: IoError unless framesLeft more of its size fit.
    void checkDisk(int64_t framesLeft) const;
    RenderSummary writeOutputs(const Loop& loop) const;

    const RenderRequest& mRequest;
    const store::Manifest& mManifest;
    FrameTransport& mTransport;
    NodesInfo mNodes;
};

}  // namespace voxwall::node
