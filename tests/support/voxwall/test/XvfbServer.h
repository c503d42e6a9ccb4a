// voxwall/test/XvfbServer.h — an Xvfb server for tests that open windows (test support,
// header-only; the viewer CLI tests, the cluster viewer test under mpirun, the GlfwWindow test).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

namespace voxwall::test {

/// An Xvfb server on a display it picks itself (-displayfd), so parallel tests never collide;
/// killed (by its pid) when the test ends. -noreset: by default an X server resets when its last
/// client disconnects, and a client that connects during the reset fails "Failed to open display"
/// (a test that closes its windows and opens new ones hit it; an XOpenDisplay/XCloseDisplay loop
/// fails 86 times in 2000 without the flag, never with it).
class XvfbServer {
  public:
    /// geometry: the screen, WxHxD.
    explicit XvfbServer(std::string geometry = "1024x768x24") : mGeometry(std::move(geometry)) {
        int fds[2];
        if (::pipe(fds) != 0) return;
        mPid = ::fork();
        if (mPid == 0) {
            ::close(fds[0]);
            const int devnull = ::open("/dev/null", O_WRONLY);
            ::dup2(devnull, 1);
            ::dup2(devnull, 2);
            const std::string fd = std::to_string(fds[1]);
            ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", mGeometry.c_str(),
                     "-nolisten", "tcp", "-noreset", static_cast<char*>(nullptr));
            ::_exit(127);
        }
        ::close(fds[1]);
        std::string number;
        pollfd p{fds[0], POLLIN, 0};
        while (::poll(&p, 1, 15000) > 0) {
            char c;
            if (::read(fds[0], &c, 1) != 1 || c == '\n') break;
            number += c;
        }
        ::close(fds[0]);
        if (!number.empty()) mDisplay = ":" + number;
    }
    ~XvfbServer() {
        if (mPid > 0) {
            ::kill(mPid, SIGTERM);
            ::waitpid(mPid, nullptr, 0);
        }
    }
    const std::string& display() const { return mDisplay; }

  private:
    std::string mGeometry;
    pid_t mPid = -1;
    std::string mDisplay;
};

}  // namespace voxwall::test
