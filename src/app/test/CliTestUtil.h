// Helpers for command-line tests: run the built `voxwall` and capture exit code and output.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "voxwall/test/Shell.h"
#include "voxwall/test/TempDir.h"

namespace voxwall::test {

struct CliResult {
    int exitCode = -1;
    std::string out;  ///< stdout and stderr together (runVoxwall), or stdout only (runVoxwallSplit)
    std::string err;  ///< stderr (runVoxwallSplit only)
    int lines() const {
        int n = 0;
        for (char c : out) n += c == '\n';
        return n;
    }
};

/// Runs `voxwall ARGS` through the shell (args are passed as written: quote what needs it);
/// `redirect` says where stderr goes.
inline CliResult runShell(const std::string& args, const std::string& redirect) {
    const auto s = runShellCommand(std::string(VOXWALL_EXE) + " " + args + " " + redirect);
    CliResult r;
    r.exitCode = s.exitCode;
    r.out = s.out;
    return r;
}

/// stdout and stderr together in `out`.
inline CliResult runVoxwall(const std::string& args) {
    return runShell(args, "2>&1");
}

/// stdout in `out`, stderr in `err` (through a file next to `scratch`).
inline CliResult runVoxwallSplit(const std::string& args, const std::filesystem::path& scratchDir) {
    const auto errFile = scratchDir / "stderr.txt";
    CliResult r = runShell(args, "2>" + errFile.string());
    std::ifstream f(errFile);
    r.err.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return r;
}

using CliTempDir = TempDir;

inline void writeBytes(const std::filesystem::path& p, const std::vector<unsigned char>& bytes) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

inline std::vector<unsigned char> readBytes(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// The shape of every error: exit `code`, exactly one line, naming `mention` (a file or option).
inline void expectOneLineError(const CliResult& r, int code, const std::string& mention) {
    EXPECT_EQ(r.exitCode, code) << r.out;
    EXPECT_EQ(r.lines(), 1) << r.out;
    EXPECT_NE(r.out.find(mention), std::string::npos)
        << "message should name '" << mention << "': " << r.out;
}

/// `voxwall extract STORE t/name ARGS` (expected to succeed); the bytes it wrote.
inline std::vector<unsigned char> extractBytes(const CliTempDir& t, const std::string& store,
                                               const std::string& name, const std::string& args) {
    const auto r = runVoxwall("extract " + store + " " + (t / name) + " " + args);
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return readBytes(t / name);
}

/// A small (32^3) Shepp-Logan phantom store made by `voxwall demo` in `t`; returns its path.
inline std::string phantomStore(const CliTempDir& t) {
    const auto r = runVoxwall("-q demo --out " + (t / "demo") + " --size 32");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return t / "demo/phantom.store";
}

}  // namespace voxwall::test
