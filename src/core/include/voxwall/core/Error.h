// voxwall/core/Error.h — the one exception hierarchy of voxwall.
//
// Expected failures (a bad file, a bad option, a missing brick) are thrown as one of these, with
// the file and the problem in the message, and `main` turns them into one line on stderr and a
// non-zero exit code. Contract violations inside the program use VOXWALL_CHECK, which throws
// InternalError: loud, but still never a crash or a signal.
#pragma once

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace voxwall {

/// Exit codes of the `voxwall` command (documented in the README).
enum ExitCode : int {
    kExitOk = 0,
    kExitInternal = 1,  ///< a bug: a failed internal check
    kExitUsage = 2,     ///< bad command line or option value
    kExitIo = 3,        ///< a file or folder missing, unreadable, unwritable, or already there
    kExitFormat = 4,    ///< input or store content is corrupt, truncated or unsupported
    kExitRuntime = 5,   ///< the environment failed (no GL context, MPI peer died, ...)
};

class Error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
    virtual int exitCode() const noexcept { return kExitInternal; }
};

/// A bad option value or an impossible combination of options.
class ValueError : public Error {
  public:
    using Error::Error;
    int exitCode() const noexcept override { return kExitUsage; }
};

/// A file that cannot be opened, read or written, or an output that already exists.
class IoError : public Error {
  public:
    using Error::Error;
    int exitCode() const noexcept override { return kExitIo; }
};

/// Content that is corrupt, truncated, inconsistent or of an unsupported kind.
class FormatError : public Error {
  public:
    using Error::Error;
    int exitCode() const noexcept override { return kExitFormat; }
};

/// The environment failed: no GL context, an MPI peer died.
class RuntimeError : public Error {
  public:
    using Error::Error;
    int exitCode() const noexcept override { return kExitRuntime; }
};

class InternalError : public Error {
  public:
    using Error::Error;
};

/// "path: message", the shape of every file-related error line.
inline std::string fileMessage(const std::filesystem::path& path, const std::string& message) {
    return fmt::format("{}: {}", path.string(), message);
}

template <class E, class... Args>
[[noreturn]] void fail(const std::filesystem::path& path, fmt::format_string<Args...> f,
                       Args&&... args) {
    throw E(fileMessage(path, fmt::format(f, std::forward<Args>(args)...)));
}

}  // namespace voxwall

#define VOXWALL_CHECK(cond)                                                                     \
    do {                                                                                        \
        if (!(cond))                                                                            \
            throw ::voxwall::InternalError(                                                     \
                ::fmt::format("internal check failed: {} ({}:{})", #cond, __FILE__, __LINE__)); \
    } while (0)
