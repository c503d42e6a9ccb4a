// voxwall/remote/RemoteServer.h — the web remote of `voxwall view --remote [HOST:]PORT`: the page
// (compiled in), its API and a WebSocket that pushes the wall's picture and state to every
// browser (docs/VIEWER.md "The web remote").
//
// The server runs on a thread of its own (one Boost.Asio io_context, every connection
// asynchronous, so a slow or hostile client holds no other). It never touches the viewer: the
// viewer's frame loop takes the changes that requests ask for from a bounded inbox once per
// frame (drain) and hands the server its picture and state (publish); both hold a mutex only to
// move a few pointers, so nothing a client does can stall the loop.
//
// Safety: every request carries the token (query ?token= or Authorization: Bearer, compared in
// constant time), else 401 (logged); headers, bodies and WebSocket messages have size limits,
// connections a count limit, reads a timeout; a WebSocket upgrade whose Origin is not this
// server's is refused; only the page and the API are served, no path names a file.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/remote/Change.h"
#include "voxwall/render/Image.h"

namespace voxwall::remote {

struct RemoteOptions {
    std::string host = "127.0.0.1";
    int port = 0;       ///< 0: any free port (port() says which)
    std::string token;  ///< required in every request
    ChangeRules rules;
    int maxConnections = 64;            ///< HTTP and WebSocket together; more are closed at once
    size_t maxHeaderBytes = 8 << 10;    ///< a request's header
    size_t maxBodyBytes = 64 << 10;     ///< a request's body (413 above)
    size_t maxMessageBytes = 16 << 10;  ///< a WebSocket message
    double requestTimeoutS = 10;        ///< a request must arrive in this time (slow clients)
    double idleTimeoutS = 30;           ///< a WebSocket without traffic (pings answered count)
    size_t inboxLimit = 128;            ///< changes waiting for the loop; more: 503 / dropped
    size_t drainLimit = 32;             ///< changes the loop takes per frame
    int jpegQuality = 80;
};

/// What the server has seen (for tests and the log).
struct RemoteCounters {
    uint64_t requests = 0, unauthorized = 0, badRequests = 0, tooLarge = 0, timeouts = 0;
    uint64_t refusedConnections = 0, badOrigin = 0, wsMessages = 0, dropped = 0;
    int connections = 0, websockets = 0;
};

class RemoteServer {
  public:
    /// Listens and starts the server's thread; RuntimeError "`remote` HOST:PORT: ..."
    /// (core/OptionNames.h) if it cannot listen there.
    explicit RemoteServer(RemoteOptions options);
    ~RemoteServer();
    RemoteServer(const RemoteServer&) = delete;
    RemoteServer& operator=(const RemoteServer&) = delete;

    int port() const;
    /// http://HOST:PORT/?token=TOKEN
    std::string url() const;

    /// The frame loop: the changes that arrived since the last call, oldest first, at most
    /// drainLimit of them (the rest wait for the next frame).
    std::vector<Change> drain();
    /// The frame loop: the current state (GET /api/state, pushed to the page) and, when it
    /// changed, the picture (nullptr: the last one still holds). Never waits for a client; the
    /// JPEG is encoded on the server's thread when a client wants it.
    void publish(nlohmann::json state, std::shared_ptr<const render::Image> picture);

    RemoteCounters counters() const;

    struct Impl;  ///< the server's internals (RemoteServer.cpp)

  private:
    std::unique_ptr<Impl> mImpl;
};

/// 128 random bits as 32 hex digits (getrandom).
std::string randomToken();
/// The page, as compiled in.
std::string_view remotePage();
/// JPEG of an RGBA image (libturbojpeg); RuntimeError if the encoder fails.
std::string encodeJpeg(const render::Image& image, int quality);

}  // namespace voxwall::remote
