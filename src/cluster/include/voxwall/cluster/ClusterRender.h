// voxwall/cluster/ClusterRender.h — `voxwall render` on a cluster: the entry points the render
// command calls. MPI-free header; the MPI code is private to the module.
//
// Under `mpirun -np N` (N > 1) rank 0 is the front-end (view state, refinement clock, mosaic,
// wall.png / levels.png / stats.json) and ranks 1..N-1 are render nodes (ClusterWorker). Without
// mpirun, or with -np 1, one process is front-end and node at once, without MPI; that path is
// only taken for a camera path (a plain render stays RenderJob::run).
#pragma once

#include <filesystem>
#include <functional>

#include "voxwall/render/RenderJob.h"

namespace voxwall::cluster {

struct ClusterOptions {
    double refineMs = 250;             ///< --refine-ms: time between refinement steps
    std::filesystem::path cameraPath;  ///< --camera-path (empty: one still frame)
    int mosaicWidth = 4096;            ///< wall.png / frame mosaics at most this wide
    /// A frame whose nodes have not all answered within this many seconds ends the job (a hung
    /// or lost node). $VOXWALL_FRAME_TIMEOUT overrides it.
    double frameTimeoutS = 60;
};

struct RenderRequest {
    render::RenderJob job;
    ClusterOptions cluster;
};

/// Ranks of the MPI job this process belongs to, from the launcher's environment
/// (OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_SIZE); 1 when not started by mpirun.
int launchedRanks();

/// Runs a command body on every rank of an MPI launch (launchedRanks() > 1): MPI is initialised
/// first, and an error thrown before the ranks have met (a store one rank cannot open, a bad
/// file) is reported at their first meeting, so the front-end prints one line naming the rank
/// and host and every rank exits with that error's code instead of hanging. Without MPI it just
/// calls body.
int guardLaunch(const std::function<int()>& body);

/// Renders the request on the ranks there are (one process when launchedRanks() == 1). Prints
/// the summary on the front-end; returns the exit code. Faults end every rank: one message and
/// MPI_Abort.
int runDistributedRender(const RenderRequest& request);

}  // namespace voxwall::cluster
