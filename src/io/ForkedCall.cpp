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
    Fd msgRead{msg[0]}, msgWrite{msg[1]}, errRead{err[0]}, errWrite{err[1]};
    // Nothing buffered is left to be written twice, should the library call exit() in the child.
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0)
        fail<RuntimeError>(whole, "cannot fork a {} reader: {}", library, std::strerror(errno));
    if (pid == 0) {
        // The child: never returns into the caller's frames, whatever happens.
        ::dup2(errWrite.fd, STDERR_FILENO);
        if (const auto hook = gChildHook.load()) hook();
        ForkedChannel ch(msgWrite.fd);
        try {
            const std::vector<std::byte> result = work(ch);
            ch.send('R', result);
        } catch (const Error& e) {
            const std::string what = e.what();
            std::vector<std::byte> p(1 + what.size());
            p[0] = std::byte(e.exitCode());
            std::memcpy(p.data() + 1, what.data(), what.size());
            ch.send('E', p);
        } catch (const std::exception& e) {
            const std::string what = fileMessage(whole, fmt::format("{}: {}", library, e.what()));
            std::vector<std::byte> p(1 + what.size());
            p[0] = std::byte(kExitFormat);
            std::memcpy(p.data() + 1, what.data(), what.size());
            ch.send('E', p);
        } catch (...) {
            ::_exit(4);
        }
        ::_exit(0);
    }
    msgWrite.close();
    errWrite.close();

    // The parent: read both pipes until the child closes them (poll: a child filling its stderr
    // pipe must not block while we wait on the other).
    std::string stderrText;
    char head[9];
    size_t headGot = 0;
    char type = 0;
    uint64_t need = 0, got = 0;
    std::vector<std::byte> payload, result;
    bool haveResult = false;
    std::optional<std::pair<int, std::string>> childError;
    std::optional<uint32_t> current;
    // A child silent for `timeout` seconds (no message, no stderr) is hung: killed, an error.
    using Clock = std::chrono::steady_clock;
    const auto quiet = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(std::min(timeout, 1e7)));
    auto deadline = Clock::now() + quiet;
    bool timedOut = false;
    auto finishMessage = [&] {
        if (type == 'P' && payload.size() == 4) {
            uint32_t i;
            std::memcpy(&i, payload.data(), 4);
            current = i;
        } else if (type == 'R') {
            haveResult = true;
            if (!(into.size() == need && need > 0)) result = std::move(payload);
        } else if (type == 'E' && !payload.empty()) {
            childError.emplace(
                int(payload[0]),
                std::string(reinterpret_cast<const char*>(payload.data()) + 1, payload.size() - 1));
        }
        payload.clear();
        headGot = 0;
        need = got = 0;
    };
    while (msgRead.fd >= 0 || errRead.fd >= 0) {
        pollfd fds[2] = {{msgRead.fd, POLLIN, 0}, {errRead.fd, POLLIN, 0}};
        const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
        if (left.count() <= 0) {
            ::kill(pid, SIGKILL);
            timedOut = true;
            break;
        }
        const int ready = ::poll(fds, 2, int(std::min<int64_t>(left.count(), 1 << 30)));
        if (ready < 0) {
            if (errno == EINTR) continue;
            break;
        }
        if (ready == 0) continue;
        deadline = Clock::now() + quiet;
        if (errRead.fd >= 0 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR))) {
            char buf[4096];
            const ssize_t n = ::read(errRead.fd, buf, sizeof buf);
            if (n > 0) {
                stderrText.append(buf, size_t(n));
                if (stderrText.size() > 16384) stderrText.erase(0, stderrText.size() - 8192);
            } else if (n == 0 || errno != EINTR) {
                errRead.close();
            }
        }
        if (msgRead.fd >= 0 && (fds[0].revents & (POLLIN | POLLHUP | POLLERR))) {
            if (headGot < 9) {
                const ssize_t n = ::read(msgRead.fd, head + headGot, 9 - headGot);
                if (n <= 0) {
                    if (n < 0 && errno == EINTR) continue;
                    msgRead.close();
                    continue;
                }
                headGot += size_t(n);
                if (headGot == 9) {
                    type = head[0];
                    std::memcpy(&need, head + 1, 8);
                    got = 0;
                    const bool direct = type == 'R' && into.size() == need && need > 0;
                    if (!direct) payload.resize(size_t(std::min<uint64_t>(need, 1u << 30)));
                    if (need == 0) finishMessage();
                }
            } else {
                const bool direct = type == 'R' && into.size() == need && need > 0;
                std::byte* dst = direct ? into.data() : payload.data();
                if (!direct && payload.size() < need) payload.resize(size_t(need));
                const ssize_t n = ::read(msgRead.fd, dst + got, size_t(need - got));
                if (n <= 0) {
                    if (n < 0 && errno == EINTR) continue;
                    msgRead.close();
                    continue;
                }
                got += uint64_t(n);
                if (got == need) finishMessage();
            }
        }
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (childError) rethrow(childError->first, childError->second);
    if (timedOut) {
        fs::path file = current && *current < items.size() ? items[*current] : whole;
        fail<FormatError>(file,
                          "{} was stopped after {} s without progress reading it (a hang in {}?; "
                          "VOXWALL_{}_TIMEOUT sets the limit)",
                          library, timeout, library, library);
    }
    if (haveResult && WIFEXITED(status) && WEXITSTATUS(status) == 0) return result;
    fs::path file = current && *current < items.size() ? items[*current] : whole;
    if (!(current && *current < items.size()) && blame)
        if (const auto found = blame()) file = *found;
    const std::string said = lastLine(stderrText);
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

}  // namespace voxwall::io
