// voxwall hostfile WALL [--front-end HOST] [--out FILE] — an Open MPI hostfile for a wall: the
// front-end (rank 0) first, then the wall's node hosts with one slot per node (docs/CLUSTER.md).
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "voxwall/cluster/Hostfile.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"

namespace voxwall::app {
namespace {

struct HostfileCli {
    std::string wall;
    std::string frontEnd = "localhost";
    std::string out;
};

int runHostfile(const HostfileCli& c) {
    const wall::Wall w = wall::Wall::resolve(c.wall);
    const std::string text = cluster::hostfileFor(w, c.frontEnd);
    if (c.out.empty()) {
        fmt::print("{}", text);
        return 0;
    }
    writeFileAtomic(c.out, text);
    fmt::print("wrote {}: {} ranks (front-end + {} nodes)\n", c.out, cluster::ranksFor(w),
               w.nodes.size());
    return 0;
}

CommandRegistration reg("hostfile", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand(
        "hostfile",
        "Print an Open MPI hostfile for a wall (rank 0 the front-end, one rank per node)");
    auto c = std::make_shared<HostfileCli>();
    sub->add_option("WALL", c->wall, "Wall preset or file")->required();
    sub->add_option("--front-end", c->frontEnd, "Host of the front-end (rank 0)")
        ->capture_default_str();
    sub->add_option("--out", c->out, "Write to this file instead of stdout");
    return [c] { return runHostfile(*c); };
});

}  // namespace
}  // namespace voxwall::app
