// voxwall/test/HttpClient.h — plain HTTP/1.1 over blocking sockets to 127.0.0.1, for the tests of
// the web remote (test support, header-only): raw requests (so that tests can send broken,
// slow or huge ones), their status and body.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>

namespace voxwall::test {

/// A blocking TCP connection to the server.
class Conn {
  public:
    explicit Conn(int port) {
        fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(uint16_t(port));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
            ::close(fd);
            fd = -1;
        }
    }
    ~Conn() {
        if (fd >= 0) ::close(fd);
    }
    Conn(const Conn&) = delete;
    bool send(const std::string& s) {
        size_t off = 0;
        while (off < s.size()) {
            const ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
            if (n <= 0) return false;
            off += size_t(n);
        }
        return true;
    }
    /// Bytes until the peer closes, `until` appears with a complete body, or timeoutMs passes.
    std::string receive(int timeoutMs = 5000, bool untilClosed = false) {
        std::string out;
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
        for (;;) {
            if (!untilClosed && complete(out)) return out;
            const int left = int(std::chrono::duration_cast<std::chrono::milliseconds>(
                                     end - std::chrono::steady_clock::now())
                                     .count());
            if (left <= 0) return out;
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, left) <= 0) return out;
            char buf[65536];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            if (n <= 0) {
                closed = true;
                return out;
            }
            out.append(buf, size_t(n));
        }
    }
    /// A whole HTTP response (header and Content-Length body) is in `s`.
    static bool complete(const std::string& s) {
        const size_t h = s.find("\r\n\r\n");
        if (h == std::string::npos) return false;
        const size_t cl = s.find("Content-Length: ");
        if (cl == std::string::npos || cl > h) return true;
        return s.size() >= h + 4 + std::stoul(s.substr(cl + 16));
    }
    int fd = -1;
    bool closed = false;
};

inline int status(const std::string& response) {
    return response.size() > 12 ? std::stoi(response.substr(9, 3)) : 0;
}
inline std::string body(const std::string& response) {
    const size_t h = response.find("\r\n\r\n");
    return h == std::string::npos ? "" : response.substr(h + 4);
}

inline std::string request(const std::string& method, const std::string& target,
                           const std::string& extraHeaders = "", const std::string& payload = "") {
    return method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extraHeaders +
           "Content-Length: " + std::to_string(payload.size()) + "\r\n\r\n" + payload;
}
inline std::string bearerHeader(const std::string& token) {
    return "Authorization: Bearer " + token + "\r\n";
}

/// One request on its own connection; the whole response.
inline std::string roundTrip(int port, const std::string& req, int timeoutMs = 5000) {
    Conn c(port);
    if (c.fd < 0 || !c.send(req)) return "";
    return c.receive(timeoutMs);
}

/// A port that was free a moment ago (for a server started by another process).
inline int freePort() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    int port = 0;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
        port = ntohs(a.sin_port);
    ::close(fd);
    return port;
}

}  // namespace voxwall::test
