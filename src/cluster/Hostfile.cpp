// Hostfile.cpp — Open MPI hostfile from a wall's node list.
#include "voxwall/cluster/Hostfile.h"

#include <map>
#include <vector>

#include <fmt/format.h>

namespace voxwall::cluster {

std::string hostfileFor(const wall::Wall& wall, const std::string& frontEndHost) {
    // Slots in order of first appearance, the front-end's host first: Open MPI's default
    // by-slot mapping then fills rank 0 on the front-end and the render ranks on the nodes'
    // hosts. The ranks find their nodes by host name (TileAssignment), so order within a host
    // does not matter.
    std::vector<std::string> hosts{frontEndHost};
    std::map<std::string, int> slots{{frontEndHost, 1}};
    for (const auto& n : wall.nodes) {
        if (!slots.count(n.host)) hosts.push_back(n.host);
        ++slots[n.host];
    }
    std::string out = fmt::format(
        "# Open MPI hostfile for the {} wall: rank 0 is the front-end on {}, then one rank per "
        "node.\n"
        "# mpirun --hostfile THIS_FILE -np {} voxwall render STORE --wall {} ...\n",
        wall.name, frontEndHost, wall.nodes.size() + 1, wall.name);
    for (const auto& h : hosts) out += fmt::format("{} slots={}\n", h, slots[h]);
    return out;
}

}  // namespace voxwall::cluster
