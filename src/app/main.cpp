// voxwall — giga-scale multiresolution volume rendering on display walls.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include <fmt/format.h>

#include "Command.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/Log.h"
#include "voxwall/core/OptionNames.h"

namespace voxwall::app {

std::vector<RegisteredCommand>& commandRegistry() {
    static std::vector<RegisteredCommand> registry;
    return registry;
}

CommandRegistration::CommandRegistration(std::string name, CommandSetup setup) {
    commandRegistry().push_back({std::move(name), std::move(setup)});
}

std::vector<double> parseList(const std::string& option, const std::string& text, size_t n) {
    std::vector<double> out;
    size_t pos = 0;
    while (pos <= text.size()) {
        const size_t comma = text.find(',', pos);
        const std::string part =
            text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        try {
            size_t used = 0;
            out.push_back(std::stod(part, &used));
            if (used != part.size()) throw std::invalid_argument(part);
        } catch (const std::exception&) {
            throw ValueError(fmt::format("{}: '{}' is not a list of {} numbers", option, text, n));
        }
        if (comma == std::string::npos) break;
        pos = comma + 1;
    }
    if (out.size() != n)
        throw ValueError(fmt::format("{}: '{}' is not a list of {} numbers", option, text, n));
    return out;
}

Vec3i parseDims(const std::string& option, const std::string& text, size_t n) {
    const auto v = parseList(option, text, n);
    for (double x : v)
        if (x < 1 || x != std::floor(x) || x > 1e7)
            throw ValueError(fmt::format("{}: '{}' must be positive integers", option, text));
    return {int64_t(v[0]), int64_t(v[1]), n == 3 ? int64_t(v[2]) : 0};
}

}  // namespace voxwall::app

namespace {

// The last word of a process that crashes anyway: one line on stderr saying so, then the
// default action (the exit status and a core dump stay what they would be). Our own code turns
// its errors into exceptions; what ends here is mostly the OpenGL driver, e.g. Mesa's shader
// compiler when `ulimit -v` leaves it no memory, which is worth saying.
char gCrashNote[256] = "";

void onCrash(int sig) {
    const char* what = sig == SIGSEGV  ? "a segmentation fault"
                       : sig == SIGBUS ? "a bus error"
                       : sig == SIGILL ? "an illegal instruction"
                                       : "an arithmetic fault";
    auto put = [](const char* text) { (void)!::write(2, text, std::strlen(text)); };
    put("voxwall: error: the process crashed with ");
    put(what);
    put(gCrashNote);
    put("\n");
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

/// Under mpirun every rank parses the same command line: --help is printed by rank 0 only.
bool firstRank() {
    for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
        if (const char* v = std::getenv(var)) return std::atoi(v) == 0;
    return true;
}

void installCrashReport() {
    rlimit as{};
    if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
        std::snprintf(gCrashNote, sizeof gCrashNote,
                      " (the address space is limited to %llu MiB, ulimit -v: a library such as "
                      "the OpenGL driver may have run out of memory)",
                      static_cast<unsigned long long>(as.rlim_cur >> 20));
    for (int sig : {SIGSEGV, SIGBUS, SIGILL, SIGFPE}) std::signal(sig, onCrash);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace voxwall;
    installCrashReport();
    if (std::getenv("VOXWALL_DEBUG_CRASH")) std::raise(SIGSEGV);  // the crash report's test
    CLI::App cli{"voxwall: giga-scale multiresolution volume rendering on tiled display walls"};
    cli.require_subcommand(1);
    int verbosity = 1;
    cli.add_flag_function(
        "-v,--verbose", [&](int64_t n) { verbosity = 1 + int(n); }, "More log output");
    cli.add_flag_function(
        "-q,--quiet", [&](int64_t) { verbosity = 0; }, "Only warnings and errors");

    auto& registry = app::commandRegistry();
    std::sort(registry.begin(), registry.end(), [](auto& a, auto& b) { return a.name < b.name; });
    std::map<CLI::App*, app::CommandRun> runs;
    try {
        for (auto& cmd : registry) {
            const size_t before = cli.get_subcommands({}).size();
            auto run = cmd.setup(cli);
            auto subs = cli.get_subcommands({});
            if (subs.size() > before) runs[subs.back()] = std::move(run);
        }
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return firstRank() ? cli.exit(e) : 0;
        // Under mpirun rank 0 prints it once, before any rank exits (see failLaunch).
        return cluster::failLaunch(e.what(), kExitUsage);
    }
    initLogging(verbosity);
    for (auto* sub : cli.get_subcommands()) app::installFlagNames(sub->get_name());
    try {
        for (auto* sub : cli.get_subcommands())
            if (auto it = runs.find(sub); it != runs.end()) return it->second();
        std::fprintf(stderr, "voxwall: no command given\n");
        return kExitUsage;
    } catch (const Error& e) {
        std::fprintf(stderr, "voxwall: error: %s\n", withOptionNames(e.what()).c_str());
        return e.exitCode();
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "voxwall: error: out of memory\n");
        return kExitRuntime;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "voxwall: error: %s\n", e.what());
        return kExitInternal;
    }
}
