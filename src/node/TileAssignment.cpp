// TileAssignment.cpp — nodes to ranks by host, by rank order, or spread when counts differ.
#include "voxwall/node/TileAssignment.h"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

namespace voxwall::node {

TileAssignment assignTiles(const wall::Wall& wall, const std::vector<std::string>& workerHosts) {
    VOXWALL_CHECK(!workerHosts.empty());
    const size_t workers = workerHosts.size(), nodes = wall.nodes.size();
    TileAssignment a;
    a.tiles.resize(workers);
    if (workers == nodes) {
        // By host: each node goes to the next unused rank on its host. Only if every node finds
        // one, because a half-matched wall would put two nodes' tiles on one rank.
        std::vector<int> nodeOfWorker(workers, -1);
        bool all = true;
        for (size_t n = 0; n < nodes && all; ++n) {
            all = false;
            for (size_t w = 0; w < workers; ++w)
                if (nodeOfWorker[w] < 0 && workerHosts[w] == wall.nodes[n].host) {
                    nodeOfWorker[w] = int(n);
                    all = true;
                    break;
                }
        }
        // Every rank on the same host as every node (one machine) says nothing: use rank order.
        const bool oneHost =
            std::all_of(workerHosts.begin(), workerHosts.end(),
                        [&](const std::string& h) { return h == workerHosts.front(); });
        a.byHost = all && !oneHost;
        for (size_t w = 0; w < workers; ++w)
            a.tiles[w] = wall.tilesOfNode(a.byHost ? nodeOfWorker[w] : int(w));
        return a;
    }
    // Spread: the tiles in node (then display) order, cut into contiguous runs, so a rank gets
    // whole nodes where the counts allow and neighbouring tiles otherwise.
    std::vector<size_t> order;
    for (size_t n = 0; n < nodes; ++n)
        for (size_t i : wall.tilesOfNode(int(n))) order.push_back(i);
    const size_t t = order.size();
    for (size_t w = 0; w < workers; ++w) {
        const size_t begin = t * w / workers, end = t * (w + 1) / workers;
        a.tiles[w].assign(order.begin() + long(begin), order.begin() + long(end));
    }
    a.warning = fmt::format(
        "the {} wall has {} nodes but there are {} render ranks (mpirun -np {}); spreading its {} "
        "tiles over them{}",
        wall.name, nodes, workers, workers + 1, t, workers > t ? " (some ranks draw nothing)" : "");
    return a;
}

TileAssignment assignAllTiles(const wall::Wall& wall) {
    TileAssignment a;
    a.tiles.resize(1);
    a.tiles[0].resize(wall.tiles.size());
    std::iota(a.tiles[0].begin(), a.tiles[0].end(), size_t{0});
    return a;
}

}  // namespace voxwall::node
