// voxwall/cluster/ClusterRender.h — `voxwall render` and `voxwall view` on a cluster: the entry
// points the commands call. MPI-free header; the MPI code is private to the module.
//
// Under `mpirun -np N` (N > 1) rank 0 is the front-end (view state, refinement clock, mosaic;
// for render wall.png / levels.png / stats.json, for view the control window) and ranks 1..N-1
// are render nodes (ClusterWorker, with a window per tile for view). Without mpirun, or with
// -np 1, a render is one process that is front-end and node at once, without MPI (one frame of
// the node engine for a plain render, or the camera path). The request, its options and the
// local path are the node module's (voxwall/node/RenderRequest.h).
#pragma once

#include <functional>

#include "voxwall/node/RenderRequest.h"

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

/// Renders the request on the ranks there are (one process when launchedRanks() == 1). Prints
/// the summary on the front-end; returns the exit code. Faults end every rank: one message and
/// MPI_Abort.
int runDistributedRender(const node::RenderRequest& request);

/// `voxwall view` under mpirun (launchedRanks() > 1): the same start-up checks as a render,
/// then rank 0 runs frontEnd and ranks 1..N-1 draw their tiles into their windows
/// (request.cluster.windows) each frame until it finishes. Faults end every rank as above.
int runDistributedFrontEnd(const node::RenderRequest& request, const node::FrontEnd& frontEnd);

}  // namespace voxwall::cluster
