// voxwall/node/TileAssignment.h — which render rank draws which tiles.
//
// The wall config maps tiles to nodes (wall.tiles[i].node). With one render rank per node, rank
// r (1..N-1) is a node: the node on the rank's own host when every rank's host names a node
// (a real cluster, launched with `voxwall hostfile`), else node r-1 (tests on one machine). With
// another number of ranks the tiles, in node order, are spread in contiguous runs over the ranks
// there are, and the assignment says why in `warning`.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "voxwall/wall/Wall.h"

namespace voxwall::node {

struct TileAssignment {
    /// tiles[w]: indices into wall.tiles drawn by worker w (MPI rank w+1), in display order.
    std::vector<std::vector<size_t>> tiles;
    bool byHost = false;  ///< ranks matched to nodes by host name
    std::string warning;  ///< non-empty when the rank count differs from the node count
};

/// workerHosts[w]: host name of worker w (rank w+1). At least one worker.
TileAssignment assignTiles(const wall::Wall& wall, const std::vector<std::string>& workerHosts);

/// Every tile to one worker: the single-process case.
TileAssignment assignAllTiles(const wall::Wall& wall);

}  // namespace voxwall::node
