// voxwall/test/Shell.h — running a command line in tests (test support, header-only): its exit
// code, what it printed, how long it took.
#pragma once

#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <string>

namespace voxwall::test {

struct ShellResult {
    int exitCode = -1;  ///< 128 + signal when killed
    std::string out;    ///< stdout (add 2>&1 to the command for stderr too)
    double seconds = 0;
};

inline ShellResult runShellCommand(const std::string& cmd) {
    ShellResult r;
    const auto t0 = std::chrono::steady_clock::now();
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = ::pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace voxwall::test
