// ForkedCall.h — runs work in a forked child process, so that an abort or a crash inside a
// library ends the child, not voxwall; its result comes back through a pipe.
//
// Why a child process: GDCM asserts (abort()) on some real files (an RT Dose without Number of
// Frames) and no pre-check of ours can foresee every such case. Catching SIGABRT in-process is
// not enough: the handler runs with GDCM's objects half-built and its locks possibly held, the
// only ways out (longjmp, or carrying on) skip C++ destructors or leave the heap in whatever
// state the failed assertion found; a SIGSEGV from a library bug may already have corrupted our
// memory. A separate address space cannot be harmed: whatever the child does, the parent gets a
// result, an error, or a signal death it turns into a one-line FormatError naming the file.
//
// fork without exec (not a helper executable) keeps one binary and the tests in-process; the
// child runs only the calling thread, and touches the heap (glibc makes malloc fork-safe), its
// own GDCM objects and the pipe, then leaves with _exit (no atexit handlers, no stdio flushes of
// the parent's buffers). The child's stderr (an assertion's message) is captured: its last line
// goes into the error instead of onto the terminal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <vector>

namespace voxwall::io {

/// The child's side of a forked call.
class ForkedChannel {
  public:
    explicit ForkedChannel(int fd) : mFd(fd) {}
    /// Says the child now works on items[index]: a crash from here on names that file.
    void progress(uint32_t index);
    void send(char type, std::span<const std::byte> payload);

  private:
    int mFd;
};

/// Installs a function that every forked child calls first (nullptr: none, the default). For the
/// fuzz targets (fuzz/dicom.cpp): the child inherits libFuzzer's crash handlers, which would
/// report a library's abort in the child as the fuzzer's own crash (and write an artifact), where
/// voxwall sees a child that died; the hook restores the default handlers there.
void setForkedChildHook(void (*hook)());

/// Seconds a forked child may go without a message or stderr output before it is killed as hung:
/// the environment's VOXWALL_<LIBRARY>_TIMEOUT (e.g. VOXWALL_GDCM_TIMEOUT), else the default.
inline constexpr double kForkedTimeoutDefault = 120;
double forkedTimeoutSeconds(const char* library);

/// Runs work(channel) in a forked child and returns the bytes it returned; with `into` of that
/// exact size they are written there instead (and an empty vector is returned). A voxwall::Error
/// thrown in the child is thrown here again, same class and message. A child that dies (a signal,
/// or an exit without a result) gives FormatError naming items[its last progress], or `whole`
/// before any (or what `blame`, called then, finds); `library` names what crashed ("GDCM"). A
/// child silent for forkedTimeoutSeconds(library) is killed (SIGKILL): FormatError, one line.
std::vector<std::byte> runForked(
    const std::vector<std::filesystem::path>& items, const std::filesystem::path& whole,
    const char* library, const std::function<std::vector<std::byte>(ForkedChannel&)>& work,
    std::span<std::byte> into = {},
    const std::function<std::optional<std::filesystem::path>()>& blame = {});

}  // namespace voxwall::io
