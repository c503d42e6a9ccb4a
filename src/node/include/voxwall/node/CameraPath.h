// voxwall/node/CameraPath.h — a scripted sequence of views for `voxwall render --camera-path`.
//
// A JSON list of segments (docs/CLUSTER.md). Each segment shows `frames` frames; its `view`
// keys override the view it starts from (the previous segment's end, the command line's for the
// first), and `to` (interacting segments only) is the view at its last frame, reached linearly
// (rotation, zoom, scale, pan). Interacting segments show the fallback texture; still ones
// refine. `"until": "refined"` makes a still segment last until every tile is at its final
// level (at most max_frames frames), which is what the refinement tests and benchmarks use.
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/view/ViewParams.h"

namespace voxwall::node {

struct CameraSegment {
    view::ViewParams from, to;  ///< to == from unless interacting with a `to`
    bool interacting = false;
    int frames = 1;
    bool untilRefined = false;  ///< still: until full detail (frames is then max_frames)

    view::ViewParams viewAt(int i) const;  ///< view of frame i of the segment (0 .. frames-1)
};

class CameraPath {
  public:
    /// The most frames a path may ask for, over all its segments (max_frames for `until`
    /// segments): some 55 minutes at 30 frames a second.
    static constexpr int kMaxFrames = 100000;

    /// base: the command line's view. FormatError naming `where` and the segment otherwise.
    static CameraPath fromJson(const nlohmann::json& j, const view::ViewParams& base,
                               const std::filesystem::path& where);
    static CameraPath load(const std::filesystem::path& path, const view::ViewParams& base);
    /// One still frame of `view` (a plain render through the cluster).
    static CameraPath single(const view::ViewParams& view);

    const std::vector<CameraSegment>& segments() const { return mSegments; }

  private:
    std::vector<CameraSegment> mSegments;
};

}  // namespace voxwall::node
