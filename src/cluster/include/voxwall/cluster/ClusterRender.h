// voxwall/cluster/ClusterRender.h — `voxwall render` and `voxwall view` on a cluster: the entry
// points the commands call. MPI-free header; the MPI code is private to the module.
//
// Under `mpirun -np N` (N > 1) rank 0 is the front-end (view state, refinement clock, mosaic;
// for render wall.png / levels.png / stats.json, for view the control window) and ranks 1..N-1
// are render nodes (ClusterWorker, with a window per tile for view). Without mpirun, or with
// -np 1, a render is one process that is front-end and node at once, without MPI (one frame of
// the node engine for a plain render, or the camera path). The request, its options and the
// local path are the node module's (voxwall/node/Job.h). `voxwall view` under mpirun:
// the app calls startCluster and builds its viewer over the front-end's transport.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "voxwall/node/FrameTransport.h"
#include "voxwall/node/Job.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::cluster {

/// Ranks of the MPI job this process belongs to, from the launcher's environment
/// (OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_SIZE); 1 when not started by mpirun.
int launchedRanks();

/// Runs a command body on every rank of an MPI launch (launchedRanks() > 1): MPI is initialised
/// first, and an error thrown before the ranks have met (a store one rank cannot open, a bad
/// file) is reported at their first meeting, so the front-end prints one line naming the rank
/// and host and every rank exits with that error's code instead of hanging. Without MPI it just
/// calls body.
int guardLaunch(const std::function<int()>& body);

/// A command line that did not parse (usage error, exit code): without MPI prints
/// "voxwall: <message>"; under mpirun every rank calls it and rank 0 prints that line once,
/// before any rank exits (as guardLaunch does for errors). Returns code.
int failLaunch(const std::string& message, int code);

/// Renders the request on the ranks there are (one process when launchedRanks() == 1; under
/// mpirun startCluster, then a node::RenderLoop over the front-end's side). Prints the summary
/// on the front-end; returns the exit code. Faults end every rank: one message and MPI_Abort.
int runDistributedRender(const node::RenderRequest& request);

/// Rank 0's side of a started MPI job: the transport to the render nodes, what they said at
/// start-up, and the store's manifest as rank 0 opened it. A front-end (a render's
/// node::RenderLoop, the app's viewer) runs its own frame loop over `transport` and ends it
/// with transport->finish().
struct ClusterFrontEnd {
    std::unique_ptr<node::FrameTransport> transport;  ///< over MPI (MpiTransport)
    node::NodesInfo info;
    store::Manifest manifest;
};

/// What startCluster leaves a rank with.
struct ClusterStart {
    /// Rank 0, every node ready: the front-end's side, for the caller to drive. Empty on ranks
    /// 1..N-1 (done: they drew frames until the front-end quit) and when start-up failed.
    std::optional<ClusterFrontEnd> frontEnd;
    int exitCode = 0;  ///< without a front-end: this rank's exit code
};

/// Starts the MPI job (launchedRanks() > 1, inside guardLaunch), in steps: meeting 1 (every rank
/// opened the same store), the tile assignment (by host), meeting 2 (every node made its
/// NodeRenderer, fallback texture and, with request.node.windows, its tile windows). Then
/// ranks 1..N-1 are render nodes (ClusterWorker) until the front-end quits, and rank 0 returns
/// the front-end's side. An error a front-end throws ends every rank in guardLaunch: one line
/// naming the lost node or the front-end, MPI_Abort. A node's error ends them likewise.
ClusterStart startCluster(const node::RenderRequest& request);

}  // namespace voxwall::cluster
