// ClusterRender.cpp — choosing the single-process or the MPI path, the start-up checks of an
// MPI job (store on every node, the same store everywhere, a renderer on every node), and the
// single-process transport.
#include "voxwall/cluster/ClusterRender.h"

#include <cstdlib>
#include <map>
#include <new>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "ClusterWorker.h"
#include "MpiSession.h"
#include "MpiTransport.h"
#include "NodeWindows.h"
#include "voxwall/core/Error.h"
#include "voxwall/node/ClusterMaster.h"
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

int runMpi(MpiSession& mpi, const node::RenderRequest& request, const node::FrontEnd* frontEnd) {
    const auto& job = request.job;
    // Meeting 1: every rank has opened the store, and it is the same store.
    RankStatus st;
    std::optional<store::VolumeStore> store;
    try {
        node::checkAllTiles(request);
        store.emplace(job.storeDir);
        st.manifestHash = manifestHash(store->manifest());
        st.store = job.storeDir.string();
    } catch (const Error& e) {
        st.code = e.exitCode();
        st.message = e.what();
    }
    // (The verdict also compares the manifest hashes: the same store everywhere.)
    if (const int rc = mpi.verdict(mpi.meet(st))) return rc;

    std::vector<std::string> workerHosts;
    for (int r = 1; r < mpi.size(); ++r) workerHosts.push_back(mpi.hostOf(r));
    const node::TileAssignment assignment = node::assignTiles(job.wall, workerHosts);

    if (mpi.rank() == 0) {
        if (!assignment.warning.empty()) spdlog::warn("{}", assignment.warning);
        const auto nodes = mpi.meet({});
        if (const int rc = mpi.verdict(nodes)) return rc;
        int fallbackLevel = 0;
        for (const auto& n : nodes)
            if (n.rank > 0) fallbackLevel = std::max(fallbackLevel, n.status.fallbackLevel);
        MpiTransport transport(mpi);
        nlohmann::json ranks = nlohmann::json::array();
        for (int r = 1; r < mpi.size(); ++r) {
            nlohmann::json tiles = nlohmann::json::array();
            for (size_t i : assignment.tiles[size_t(r - 1)])
                tiles.push_back({job.wall.tiles[i].col, job.wall.tiles[i].row});
            ranks.push_back({{"rank", r}, {"host", mpi.hostOf(r)}, {"tiles", std::move(tiles)}});
        }
        node::ClusterInfo info;
        info.ranks = mpi.size();
        info.fallbackLevel = fallbackLevel;
        info.gl = nodes.at(1).status.info;
        info.renderer = nodeRenderers(nodes);
        info.assignment = {
            {"by_host", assignment.byHost}, {"warning", assignment.warning}, {"ranks", ranks}};
        try {
            if (frontEnd) return (*frontEnd)(transport, info, store->manifest());
            node::ClusterMaster master(request, store->manifest(), transport, info);
            master.extraStats["assignment"] = info.assignment;
            master.run();
            return 0;
        } catch (const NodeLostError& e) {
            mpi.abortJob(fmt::format("{}; ending the job", e.what()), e.exitCode());
        } catch (const Error& e) {
            mpi.abortJob(fmt::format("{}, the front-end: {}", mpi.who(), e.what()), e.exitCode());
        } catch (const std::exception& e) {
            mpi.abortJob(fmt::format("{}, the front-end: {}", mpi.who(), e.what()), kExitInternal);
        }
    }

    // A render node. Its info lines would repeat the front-end's N-1 times: warnings and errors
    // only, unless debugging (-vv).
    if (spdlog::get_level() > spdlog::level::debug) spdlog::set_level(spdlog::level::warn);
    // Meeting 2: every node has a GL context, its fallback texture and its windows.
    std::unique_ptr<node::NodeRenderer> node;
    std::unique_ptr<NodeWindows> windows;
    RankStatus mine;
    try {
        const auto& myTiles = assignment.tiles[size_t(mpi.rank() - 1)];
        auto setup = node::nodeSetup(request, myTiles);
        setup.windows = request.cluster.windows.enabled;
        setup.readBack = false;  // the worker reads what it sends and writes (ClusterWorker)
        node = std::make_unique<node::NodeRenderer>(*store, std::move(setup), job.platform);
        mine.fallbackLevel = node->fallbackLevel();
        mine.info = node->glDescription();
        mine.renderer = std::string(render::rendererName(node->renderer()));
        if (request.cluster.windows.enabled)
            windows = std::make_unique<NodeWindows>(job.wall, myTiles, request.cluster.windows);
    } catch (const Error& e) {
        mine.code = e.exitCode();
        mine.message = e.what();
    }
    if (const int rc = mpi.verdict(mpi.meet(mine))) return rc;
    try {
        ClusterWorker worker(mpi, *node, request, windows.get());
        return worker.run();
    } catch (const Error& e) {
        mpi.abortJob(fmt::format("{}: {}", mpi.who(), e.what()), e.exitCode());
    } catch (const std::exception& e) {
        mpi.abortJob(fmt::format("{}: {}", mpi.who(), e.what()), kExitInternal);
    }
}

int failEarly(MpiSession& mpi, const std::string& message, int code) {
    // Before the ranks have met, the others are waiting at the first meeting: join it with the
    // error so that they all stop together. After it, they are in the frame loop: abort.
    if (mpi.meetings() == 0) {
        RankStatus s;
        s.code = code;
        s.message = message;
        return mpi.verdict(mpi.meet(s));
    }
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
    MpiSession session;
    try {
        return body();
    } catch (const Error& e) {
        return failEarly(session, e.what(), e.exitCode());
    } catch (const std::bad_alloc&) {
        return failEarly(session, "out of memory", kExitRuntime);
    } catch (const std::exception& e) {
        return failEarly(session, e.what(), kExitInternal);
    }
}

int failLaunch(const std::string& message, int code) {
    if (launchedRanks() <= 1) {
        std::fprintf(stderr, "voxwall: %s\n", message.c_str());
        return code;
    }
    // Every rank meets (the others at their first meeting) and rank 0 prints the line before
    // any rank exits: Open MPI kills the job at the first non-zero exit.
    MpiSession session;
    RankStatus s;
    s.code = code;
    s.message = message;
    s.plain = true;
    return session.verdict(session.meet(s));
}

int runDistributedRender(const node::RenderRequest& request) {
    MpiSession* mpi = MpiSession::current();
    if (!mpi || mpi->size() == 1) return node::runLocalRender(request);
    return runMpi(*mpi, request, nullptr);
}

int runDistributedFrontEnd(const node::RenderRequest& request, const node::FrontEnd& frontEnd) {
    MpiSession* mpi = MpiSession::current();
    VOXWALL_CHECK(mpi && mpi->size() > 1);
    return runMpi(*mpi, request, &frontEnd);
}

}  // namespace voxwall::cluster
