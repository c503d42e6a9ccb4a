// ForkedCall.cpp — fork, two pipes (messages, the child's stderr), poll, waitpid.
//
// Messages on the first pipe: a type byte, a 64-bit payload length, the payload. 'P' (progress:
// a uint32 item index), 'R' (the result), 'E' (an error: its exit-code byte, then the message).
#include "ForkedCall.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "voxwall/core/Error.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

void writeAll(int fd, const void* data, size_t n) {
    const auto* p = static_cast<const char*>(data);
    while (n > 0) {
        const ssize_t w = ::write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR) continue;
            ::_exit(3);  // the parent is gone: nobody to tell
        }
        p += w;
        n -= size_t(w);
    }
}

[[noreturn]] void rethrow(int code, const std::string& msg) {
    switch (code) {
        case kExitUsage:
            throw ValueError(msg);
        case kExitIo:
            throw IoError(msg);
        case kExitFormat:
            throw FormatError(msg);
        case kExitRuntime:
            throw RuntimeError(msg);
        default:
            throw InternalError(msg);
    }
}

std::string lastLine(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    const size_t nl = s.find_last_of('\n');
    if (nl != std::string::npos) s = s.substr(nl + 1);
    for (char& c : s)
        if (c == '\r' || c == '\t') c = ' ';
    if (s.size() > 300) s = s.substr(0, 297) + "...";
    return s;
}

struct Fd {
    int fd = -1;
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
    void close() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
};

std::atomic<void (*)()> gChildHook{nullptr};

}  // namespace

void setForkedChildHook(void (*hook)()) {
    gChildHook = hook;
}

double forkedTimeoutSeconds(const char* library) {
    std::string name = "VOXWALL_";
    for (const char* c = library; *c; ++c)
        name += std::isalnum(static_cast<unsigned char>(*c))
                    ? char(std::toupper(static_cast<unsigned char>(*c)))
                    : '_';
    name += "_TIMEOUT";
    const char* v = std::getenv(name.c_str());
    if (!v || !*v) return kForkedTimeoutDefault;
    char* end = nullptr;
    const double s = std::strtod(v, &end);
    if (end == v || *end != '\0' || !(s > 0) || !std::isfinite(s))
        fail<ValueError>(name, "not a positive number of seconds: '{}'", v);
    return s;
}

void ForkedChannel::progress(uint32_t index) {
    send('P', std::as_bytes(std::span(&index, 1)));
}

void ForkedChannel::send(char type, std::span<const std::byte> payload) {
    const uint64_t n = payload.size();
    char head[9];
    head[0] = type;
    std::memcpy(head + 1, &n, 8);
    writeAll(mFd, head, 9);
    writeAll(mFd, payload.data(), payload.size());
}

namespace {

void sendError(ForkedChannel& ch, int code, const std::string& what) {
    std::vector<std::byte> p(1 + what.size());
    p[0] = std::byte(code);
    std::memcpy(p.data() + 1, what.data(), what.size());
    ch.send('E', p);
}

// The child: runs `work` with its stderr on the pipe, sends the result or the error, and exits;
// it never returns into the caller's frames, whatever happens.
[[noreturn]] void runChild(int msgFd, int errFd, const fs::path& whole, const char* library,
                           const std::function<std::vector<std::byte>(ForkedChannel&)>& work) {
    ::dup2(errFd, STDERR_FILENO);
    if (const auto hook = gChildHook.load()) hook();
    ForkedChannel ch(msgFd);
    try {
        const std::vector<std::byte> result = work(ch);
        ch.send('R', result);
    } catch (const Error& e) {
        sendError(ch, e.exitCode(), e.what());
    } catch (const std::exception& e) {
        sendError(ch, kExitFormat, fileMessage(whole, fmt::format("{}: {}", library, e.what())));
    } catch (...) {
        ::_exit(4);
    }
    ::_exit(0);
}

// The parent's side of the pipes: the messages as they arrive (a result of into.size() bytes is
// read straight into `into`), and the last of the child's stderr.
class ChildPipes {
  public:
    ChildPipes(int msgFd, int errFd, std::span<std::byte> into)
        : mMsg{msgFd}, mErr{errFd}, mInto(into) {}

    // Reads both pipes until the child closes them (poll: a child filling its stderr pipe must
    // not block while we wait on the other). False when the child was silent for `quiet` (no
    // message, no stderr): hung.
    bool drain(std::chrono::steady_clock::duration quiet) {
        using Clock = std::chrono::steady_clock;
        auto deadline = Clock::now() + quiet;
        while (mMsg.fd >= 0 || mErr.fd >= 0) {
            pollfd fds[2] = {{mMsg.fd, POLLIN, 0}, {mErr.fd, POLLIN, 0}};
            const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
            if (left.count() <= 0) return false;
            const int ready = ::poll(fds, 2, int(std::min<int64_t>(left.count(), 1 << 30)));
            if (ready < 0) {
                if (errno == EINTR) continue;
                break;
            }
            if (ready == 0) continue;
            deadline = Clock::now() + quiet;
            if (mErr.fd >= 0 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR))) readStderr();
            if (mMsg.fd >= 0 && (fds[0].revents & (POLLIN | POLLHUP | POLLERR))) readMessage();
        }
        return true;
    }

    std::string stderrText;
    std::vector<std::byte> result;
    bool haveResult = false;
    std::optional<std::pair<int, std::string>> childError;
    std::optional<uint32_t> current;  // the item the child last said it works on

  private:
    void readStderr() {
        char buf[4096];
        const ssize_t n = ::read(mErr.fd, buf, sizeof buf);
        if (n > 0) {
            stderrText.append(buf, size_t(n));
            if (stderrText.size() > 16384) stderrText.erase(0, stderrText.size() - 8192);
        } else if (n == 0 || errno != EINTR) {
            mErr.close();
        }
    }
    bool direct() const { return mType == 'R' && mInto.size() == mNeed && mNeed > 0; }
    // One read of the message pipe: the 9-byte head, or some of the payload.
    void readMessage() {
        const bool inHead = mHeadGot < 9;
        std::byte* dst = nullptr;
        if (!inHead) {
            dst = direct() ? mInto.data() : mPayload.data();
            if (!direct() && mPayload.size() < mNeed) mPayload.resize(size_t(mNeed));
        }
        const ssize_t n = inHead ? ::read(mMsg.fd, mHead + mHeadGot, 9 - mHeadGot)
                                 : ::read(mMsg.fd, dst + mGot, size_t(mNeed - mGot));
        if (n <= 0) {
            if (!(n < 0 && errno == EINTR)) mMsg.close();
            return;
        }
        if (!inHead) {
            mGot += uint64_t(n);
            if (mGot == mNeed) finishMessage();
            return;
        }
        mHeadGot += size_t(n);
        if (mHeadGot < 9) return;
        mType = mHead[0];
        std::memcpy(&mNeed, mHead + 1, 8);
        mGot = 0;
        if (!direct()) mPayload.resize(size_t(std::min<uint64_t>(mNeed, 1u << 30)));
        if (mNeed == 0) finishMessage();
    }
    void finishMessage() {
        if (mType == 'P' && mPayload.size() == 4) {
            uint32_t i;
            std::memcpy(&i, mPayload.data(), 4);
            current = i;
        } else if (mType == 'R') {
            haveResult = true;
            if (!direct()) result = std::move(mPayload);
        } else if (mType == 'E' && !mPayload.empty()) {
            childError.emplace(int(mPayload[0]),
                               std::string(reinterpret_cast<const char*>(mPayload.data()) + 1,
                                           mPayload.size() - 1));
        }
        mPayload.clear();
        mHeadGot = 0;
        mNeed = mGot = 0;
    }

    Fd mMsg, mErr;
    std::span<std::byte> mInto;
    char mHead[9];
    size_t mHeadGot = 0;
    char mType = 0;
    uint64_t mNeed = 0, mGot = 0;
    std::vector<std::byte> mPayload;
};

// The child ended without a result: an error naming the item it worked on (or the one `blame`
// finds, or `whole`), what it died of, and the last line it wrote to stderr.
[[noreturn]] void failChild(const ChildPipes& pipes, int status, const std::vector<fs::path>& items,
                            const fs::path& whole, const char* library,
                            const std::function<std::optional<fs::path>()>& blame) {
    const bool known = pipes.current && *pipes.current < items.size();
    fs::path file = known ? items[*pipes.current] : whole;
    if (!known && blame)
        if (const auto found = blame()) file = *found;
    const std::string said = lastLine(pipes.stderrText);
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        const char* abbrev = sigabbrev_np(sig);
        fail<FormatError>(
            file, "{} crashed reading it (signal {}{}{}){}{}: corrupt or not readable by {}",
            library, sig, abbrev ? " SIG" : "", abbrev ? abbrev : "", said.empty() ? "" : ": ",
            said, library);
    }
    fail<FormatError>(file, "{} reader ended without a result (exit status {}){}{}", library,
                      WIFEXITED(status) ? WEXITSTATUS(status) : -1, said.empty() ? "" : ": ", said);
}

}  // namespace

std::vector<std::byte> runForked(const std::vector<fs::path>& items, const fs::path& whole,
                                 const char* library,
                                 const std::function<std::vector<std::byte>(ForkedChannel&)>& work,
                                 std::span<std::byte> into,
                                 const std::function<std::optional<fs::path>()>& blame) {
    const double timeout = forkedTimeoutSeconds(library);  // before the fork: errors here
    int msg[2], err[2];
    if (::pipe2(msg, O_CLOEXEC) != 0)
        fail<RuntimeError>(whole, "cannot create a pipe: {}", std::strerror(errno));
    if (::pipe2(err, O_CLOEXEC) != 0) {
        const int e = errno;
        ::close(msg[0]);
        ::close(msg[1]);
        fail<RuntimeError>(whole, "cannot create a pipe: {}", std::strerror(e));
    }
    Fd msgWrite{msg[1]}, errWrite{err[1]};
    // Nothing buffered is left to be written twice, should the library call exit() in the child.
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(msg[0]);
        ::close(err[0]);
        fail<RuntimeError>(whole, "cannot fork a {} reader: {}", library, std::strerror(errno));
    }
    if (pid == 0) runChild(msgWrite.fd, errWrite.fd, whole, library, work);
    msgWrite.close();
    errWrite.close();

    ChildPipes pipes(msg[0], err[0], into);
    using Clock = std::chrono::steady_clock;
    const auto quiet = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(std::min(timeout, 1e7)));
    const bool timedOut = !pipes.drain(quiet);
    if (timedOut) ::kill(pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (pipes.childError) rethrow(pipes.childError->first, pipes.childError->second);
    if (timedOut) {
        const bool known = pipes.current && *pipes.current < items.size();
        fail<FormatError>(known ? items[*pipes.current] : whole,
                          "{} was stopped after {} s without progress reading it (a hang in {}?; "
                          "VOXWALL_{}_TIMEOUT sets the limit)",
                          library, timeout, library, library);
    }
    if (pipes.haveResult && WIFEXITED(status) && WEXITSTATUS(status) == 0)
        return std::move(pipes.result);
    failChild(pipes, status, items, whole, library, blame);
}

}  // namespace voxwall::io
