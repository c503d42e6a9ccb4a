// ClusterRender.cpp — choosing the single-process or the MPI path; the start-up of an MPI job in
// steps (meeting 1: the same store everywhere; the tile assignment; meeting 2: a renderer and
// windows on every node), then rank 0's side (the front-end's transport) or a node's (the
// worker loop); one line and every rank's exit for an error on any rank.
#include "voxwall/cluster/ClusterRender.h"

#include <cstdlib>
#include <exception>
#include <map>
#include <new>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "ClusterWorker.h"
#include "MpiSession.h"
#include "MpiTransport.h"
#include "NodeWindows.h"
#include "voxwall/core/Error.h"
#include "voxwall/node/RenderLoop.h"
#include "voxwall/node/TileAssignment.h"

namespace voxwall::cluster {

namespace {

/// FNV-1a of the canonical manifest: two nodes with this hash read the same bricks.
uint64_t manifestHash(const store::Manifest& m) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : m.toJson().dump()) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

/// What the render nodes draw with: "cpu" or "gl" when they agree, else e.g. "cpu 2, gl 1".
std::string nodeRenderers(const std::vector<RankInfo>& nodes) {
    std::map<std::string, int> count;
    for (const auto& n : nodes)
        if (n.rank > 0) ++count[n.status.renderer];
    if (count.size() == 1) return count.begin()->first;
    std::string out;
    for (const auto& [name, k] : count)
        out += fmt::format("{}{} {}", out.empty() ? "" : ", ", name, k);
    return out;
}

/// Meeting 1: every rank has opened the store, and it is the same store (the verdict also
/// compares the manifest hashes). Returns the verdict: 0, with `store` open, to go on.
int meetSameStore(MpiSession& mpi, const RenderRequest& request,
                  std::optional<store::VolumeStore>& store) {
    RankStatus st;
    try {
        node::checkAllTiles(request);
        store.emplace(request.job.storeDir);
        st.manifestHash = manifestHash(store->manifest());
        st.store = request.job.storeDir.string();
    } catch (const Error& e) {
        st.code = e.exitCode();
        st.message = e.what();
    }
    return mpi.verdict(mpi.meet(st));
}

/// The tiles of each render node (ranks 1..N-1) by host, the same on every rank.
node::TileAssignment assignNodes(const MpiSession& mpi, const wall::Wall& wall) {
    std::vector<std::string> workerHosts;
    for (int r = 1; r < mpi.size(); ++r) workerHosts.push_back(mpi.hostOf(r));
    return node::assignTiles(wall, workerHosts);
}

/// The assignment as stats.json shows it: per rank its host and (col, row) tiles.
nlohmann::json assignmentJson(const MpiSession& mpi, const wall::Wall& wall,
                              const node::TileAssignment& assignment) {
    nlohmann::json ranks = nlohmann::json::array();
    for (int r = 1; r < mpi.size(); ++r) {
        nlohmann::json tiles = nlohmann::json::array();
        for (size_t i : assignment.tiles[size_t(r - 1)])
            tiles.push_back({wall.tiles[i].col, wall.tiles[i].row});
        ranks.push_back({{"rank", r}, {"host", mpi.hostOf(r)}, {"tiles", std::move(tiles)}});
    }
    return {{"by_host", assignment.byHost}, {"warning", assignment.warning}, {"ranks", ranks}};
}

/// Rank 0 after the assignment: meeting 2 (the nodes' renderers and fallback levels), then the
/// front-end's side: the MPI transport and what the nodes said.
ClusterStart frontEndSide(MpiSession& mpi, const RenderRequest& request,
                          const node::TileAssignment& assignment, const store::VolumeStore& store) {
    if (!assignment.warning.empty()) spdlog::warn("{}", assignment.warning);
    const auto nodes = mpi.meet({});
    if (const int rc = mpi.verdict(nodes)) return {std::nullopt, rc};
    ClusterFrontEnd fe{std::make_unique<MpiTransport>(mpi), {}, store.manifest()};
    fe.info.ranks = mpi.size();
    for (const auto& n : nodes)
        if (n.rank > 0)
            fe.info.fallbackLevel = std::max(fe.info.fallbackLevel, n.status.fallbackLevel);
    fe.info.gl = nodes.at(1).status.info;
    fe.info.renderer = nodeRenderers(nodes);
    fe.info.assignment = assignmentJson(mpi, request.job.wall, assignment);
    return {std::move(fe), 0};
}

/// What a render node brings to meeting 2: its NodeRenderer (its TileBackend and fallback
/// texture) and its tile windows, or the error that stopped them (in status).
struct NodeParts {
    std::unique_ptr<NodeRenderer> node;
    std::unique_ptr<NodeWindows> windows;
    RankStatus status;
};

NodeParts makeNode(const RenderRequest& request, const std::vector<size_t>& tiles,
                   store::VolumeStore& store) {
    NodeParts p;
    try {
        auto config = node::nodeConfig(request, tiles);
        config.readBack = false;  // the worker reads what it sends and writes (ClusterWorker)
        p.node = std::make_unique<NodeRenderer>(store, request.job, std::move(config));
        p.status.fallbackLevel = p.node->fallbackLevel();
        p.status.info = p.node->glDescription();
        p.status.renderer = std::string(render::rendererName(p.node->renderer()));
        if (request.node.windows.enabled)
            p.windows =
                std::make_unique<NodeWindows>(request.job.wall, tiles, request.node.windows);
    } catch (const Error& e) {
        p.status.code = e.exitCode();
        p.status.message = e.what();
    }
    return p;
}

/// A render node (ranks 1..N-1) after the assignment: meeting 2, then frames until the
/// front-end quits. Returns the exit code; an error ends the job (one line naming this rank).
int nodeSide(MpiSession& mpi, const RenderRequest& request, const std::vector<size_t>& tiles,
             store::VolumeStore& store) {
    // Its info lines would repeat the front-end's N-1 times: warnings and errors only, unless
    // debugging (-vv).
    if (spdlog::get_level() > spdlog::level::debug) spdlog::set_level(spdlog::level::warn);
    NodeParts parts = makeNode(request, tiles, store);
    if (const int rc = mpi.verdict(mpi.meet(parts.status))) return rc;
    try {
        ClusterWorker worker(mpi, *parts.node, request, parts.windows.get());
        return worker.run();
    } catch (const Error& e) {
        mpi.abortJob(fmt::format("{}: {}", mpi.who(), e.what()), e.exitCode());
    } catch (const std::exception& e) {
        mpi.abortJob(fmt::format("{}: {}", mpi.who(), e.what()), kExitInternal);
    }
}

/// An error that reached guardLaunch under mpirun. Before the ranks have met, the others are
/// waiting at the first meeting: join it with the error so that they all stop together. After
/// it, they are in the frame loop: end the job with one line, on rank 0 naming the node it lost
/// or saying that the front-end (a render's RenderLoop, the app's viewer) failed.
int failRank(MpiSession& mpi, const std::exception_ptr& error) {
    const bool frontEnd = mpi.rank() == 0 && mpi.meetings() > 0;
    int code = kExitInternal;
    std::string message = "unknown error";
    try {
        std::rethrow_exception(error);
    } catch (const NodeLostError& e) {
        if (frontEnd) mpi.abortJob(fmt::format("{}; ending the job", e.what()), e.exitCode());
        code = e.exitCode();
        message = e.what();
    } catch (const Error& e) {
        code = e.exitCode();
        message = e.what();
    } catch (const std::bad_alloc& e) {
        if (!frontEnd) code = kExitRuntime;  // the front-end names what it caught
        message = frontEnd ? e.what() : "out of memory";
    } catch (const std::exception& e) {
        message = e.what();
    } catch (...) {
    }
    if (mpi.meetings() == 0) {
        RankStatus s;
        s.code = code;
        s.message = message;
        return mpi.verdict(mpi.meet(s));
    }
    if (frontEnd) mpi.abortJob(fmt::format("{}, the front-end: {}", mpi.who(), message), code);
    mpi.abortJob(fmt::format("{}: {}", mpi.who(), message), code);
}

}  // namespace

int launchedRanks() {
    for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
        if (const char* v = std::getenv(var)) {
            const int n = std::atoi(v);
            if (n > 0) return n;
        }
    }
    return 1;
}

int guardLaunch(const std::function<int()>& body) {
    if (launchedRanks() <= 1) return body();
    MpiSession mpi;
    try {
        return body();
    } catch (...) {
        return failRank(mpi, std::current_exception());
    }
}

int failLaunch(const std::string& message, int code) {
    if (launchedRanks() <= 1) {
        std::fprintf(stderr, "voxwall: %s\n", message.c_str());
        return code;
    }
    // Every rank meets (the others at their first meeting) and rank 0 prints the line before
    // any rank exits: Open MPI kills the job at the first non-zero exit.
    MpiSession mpi;
    RankStatus s;
    s.code = code;
    s.message = message;
    s.plain = true;
    return mpi.verdict(mpi.meet(s));
}

int runDistributedRender(const RenderRequest& request) {
    MpiSession* mpi = MpiSession::current();
    if (!mpi || mpi->size() == 1) return node::runLocalRender(request);
    ClusterStart start = startCluster(request);
    if (!start.frontEnd) return start.exitCode;
    ClusterFrontEnd& fe = *start.frontEnd;
    node::RenderLoop loop(request, fe.manifest, *fe.transport, fe.info);
    loop.extraStats["assignment"] = fe.info.assignment;
    loop.run();
    return 0;
}

ClusterStart startCluster(const RenderRequest& request) {
    MpiSession* mpi = MpiSession::current();
    VOXWALL_CHECK(mpi && mpi->size() > 1);
    std::optional<store::VolumeStore> store;
    if (const int rc = meetSameStore(*mpi, request, store)) return {std::nullopt, rc};
    const node::TileAssignment assignment = assignNodes(*mpi, request.job.wall);
    if (mpi->rank() == 0) return frontEndSide(*mpi, request, assignment, *store);
    return {std::nullopt,
            nodeSide(*mpi, request, assignment.tiles[size_t(mpi->rank() - 1)], *store)};
}

}  // namespace voxwall::cluster
