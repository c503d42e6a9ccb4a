// voxwall/cluster/Hostfile.h — an Open MPI hostfile for a wall: the front-end first (rank 0),
// then every node's host with one slot per node it runs, so that `mpirun --hostfile F -np N`
// with N = nodes + 1 puts each render rank on the host the wall config names.
#pragma once

#include <string>

#include "voxwall/wall/Wall.h"

namespace voxwall::cluster {

/// The hostfile text (with a comment header giving the mpirun line).
std::string hostfileFor(const wall::Wall& wall, const std::string& frontEndHost);
/// Ranks a launch of this wall needs: one per node plus the front-end.
inline int ranksFor(const wall::Wall& wall) {
    return int(wall.nodes.size()) + 1;
}

}  // namespace voxwall::cluster
