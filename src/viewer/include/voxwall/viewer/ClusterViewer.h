// voxwall/viewer/ClusterViewer.h — `voxwall view` under mpirun: the front-end (rank 0).
//
// Its control window shows the whole wall scaled down, bezels drawn, composed from the tiles
// the render nodes drew this frame (so it shows what the wall shows), with the viewer's HUD and
// the same input as the single-machine Viewer (Interaction). Each frame it sends the nodes a
// FrameState: the view, whether the user is moving it (then every tile draws the fallback
// texture), the refinement clock's target level (cluster::RefinementClock: one level finer each
// --refine-ms once every node has it loaded, so all monitors switch in the same frame), and the
// transfer function, method and mode when a key changed them. The nodes draw into their own
// windows, one per tile, and swap after the swap barrier; their loaders read through a
// BrickCache of --cache-mb each and prefetch the hull around their tiles while idle, and they
// report what they read, which the HUD and the --log lines show.
#pragma once

#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/cluster/FrameTransport.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/viewer/Viewer.h"

namespace voxwall::viewer {

/// Runs the front-end until the control window closes, a quit key or script event, or
/// options.frames frames; ends the nodes (transport.finish()). The wall's tiles are drawn at
/// the control window's scale for the mosaic (nodes render at their own scale and send their
/// tiles downscaled to it). RuntimeError without a display for the control window.
ViewerSummary runClusterViewer(cluster::FrameTransport& transport, const cluster::ClusterInfo& info,
                               const store::Manifest& manifest, const ViewerOptions& options,
                               double tileScale);

/// The control window's wall width in pixels for these options (what the nodes scale their
/// tiles to, and the --windowed windows' scale): the wall's canvas shrunk to windowWidth.
double controlWindowFactor(const ViewerOptions& options);

}  // namespace voxwall::viewer
