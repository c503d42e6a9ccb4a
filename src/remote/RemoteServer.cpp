// RemoteServer: HTTP and WebSocket on one Boost.Asio thread (Boost.Beast), the inbox the frame
// loop drains, and the latest picture and state the loop publishes.
#include "voxwall/remote/RemoteServer.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::remote {

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;
using nlohmann::json;

/// Equal strings, in a time that depends only on their lengths (the token's length is not a
/// secret: it is always 32 hex digits, or the token file's).
bool sameSecret(std::string_view a, std::string_view b) {
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    const size_t n = std::max(a.size(), b.size());
    for (size_t i = 0; i < n; ++i)
        diff |= static_cast<unsigned char>((i < a.size() ? a[i] : 0) ^ (i < b.size() ? b[i] : 0));
    return diff == 0;
}

/// The value of `key` in a target's query (no percent-decoding: tokens are plain characters).
std::optional<std::string_view> queryValue(std::string_view target, std::string_view key) {
    const size_t q = target.find('?');
    if (q == std::string_view::npos) return std::nullopt;
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
        const size_t amp = rest.find('&');
        const std::string_view part = rest.substr(0, amp);
        if (part.size() > key.size() && part.substr(0, key.size()) == key &&
            part[key.size()] == '=')
            return part.substr(key.size() + 1);
        if (amp == std::string_view::npos) break;
        rest = rest.substr(amp + 1);
    }
    return std::nullopt;
}

std::chrono::steady_clock::duration seconds(double s) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(s));
}

}  // namespace

struct RemoteServer::Impl {
    /// The latest state and picture, as the loop published them.
    struct Published {
        uint64_t version = 0;  ///< every publish
        uint64_t pictureVersion = 0;
        std::shared_ptr<const std::string> state;
        std::shared_ptr<const render::Image> picture;
        std::shared_ptr<const std::string> jpeg;  ///< of pictureVersion, encoded on demand
        uint64_t jpegVersion = 0;
    };

    explicit Impl(RemoteOptions o);
    ~Impl();

    void accept();
    void enqueue(Change c, bool* full);
    Published snapshot(bool withJpeg);
    void notifyWebSockets();
    bool authorized(const Request& req) const;
    void logUnauthorized(const Request& req, const tcp::endpoint& peer);

    const RemoteOptions opt;
    // Loop <-> server: guarded by mutex.
    mutable std::mutex mutex;
    std::deque<Change> inbox;
    uint64_t nextId = 1;
    Published published;
    RemoteCounters counters;
    // Server thread only.
    std::vector<std::weak_ptr<struct WsSession>> websockets;

    net::io_context ioc{1};
    tcp::acceptor acceptor{ioc};
    net::steady_timer retry{ioc};
    int boundPort = 0;
    std::thread thread;
};

namespace {

using Impl = RemoteServer::Impl;

/// A connection counted against maxConnections while it lives.
struct Slot {
    Impl& s;
    explicit Slot(Impl& server) : s(server) {
        std::lock_guard lock(s.mutex);
        ++s.counters.connections;
    }
    ~Slot() {
        std::lock_guard lock(s.mutex);
        --s.counters.connections;
    }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
};

Response textResponse(const Request& req, http::status status, std::string body,
                      std::string_view type = "text/plain; charset=utf-8") {
    Response res{status, req.version()};
    res.set(http::field::server, "voxwall");
    res.set(http::field::content_type, type);
    res.set(http::field::cache_control, "no-store");
    res.set("X-Content-Type-Options", "nosniff");
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
}

}  // namespace

/// One WebSocket: changes in (the same JSON as POST /api/state), the state and picture out,
/// only ever the latest (a slow reader skips pictures, it never queues them).
struct WsSession : std::enable_shared_from_this<WsSession> {
    WsSession(tcp::socket socket, Impl& server, std::unique_ptr<Slot> slot)
        : ws(std::move(socket)), s(server), mSlot(std::move(slot)) {}

    void start(Request req) {
        beast::get_lowest_layer(ws).expires_never();  // the WebSocket's own timeouts from here
        websocket::stream_base::timeout t;
        t.handshake_timeout = seconds(s.opt.requestTimeoutS);
        t.idle_timeout = seconds(s.opt.idleTimeoutS);
        t.keep_alive_pings = true;
        ws.set_option(t);
        ws.read_message_max(s.opt.maxMessageBytes);
        ws.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
            if (ec) return;
            {
                std::lock_guard lock(self->s.mutex);
                ++self->s.counters.websockets;
            }
            self->mOpen = true;
            self->s.websockets.push_back(self);
            self->read();
            self->push();
        });
    }
    ~WsSession() {
        if (!mOpen) return;
        std::lock_guard lock(s.mutex);
        --s.counters.websockets;
    }

    void read() {
        ws.async_read(in, [self = shared_from_this()](beast::error_code ec, size_t) {
            if (ec) return;  // closed, timed out or too large: the session ends
            self->onMessage();
        });
    }
    void onMessage() {
        {
            std::lock_guard lock(s.mutex);
            ++s.counters.wsMessages;
        }
        const std::string text = beast::buffers_to_string(in.data());
        in.consume(in.size());
        try {
            bool full = false;
            s.enqueue(parseChange(parseJson(text, "WebSocket message"), s.opt.rules), &full);
        } catch (const std::exception&) {  // a bad message is counted and dropped
            std::lock_guard lock(s.mutex);
            ++s.counters.badRequests;
        }
        read();
    }
    /// Sends the latest state, then the picture if it is newer than the last one sent.
    void push() {
        if (mWriting || !mOpen) return;
        const Impl::Published p = s.snapshot(false);
        if (!p.state || p.version == mSentVersion) return;
        mSentVersion = p.version;
        mWriting = true;
        mText = p.state;
        ws.text(true);
        ws.async_write(net::buffer(*mText), [self = shared_from_this(), pv = p.pictureVersion](
                                                beast::error_code ec, size_t) {
            if (ec) return;
            self->sendPicture(pv);
        });
    }
    void sendPicture(uint64_t pictureVersion) {
        if (pictureVersion == mSentPicture || pictureVersion == 0) {
            mWriting = false;
            push();
            return;
        }
        const Impl::Published p = s.snapshot(true);
        mSentPicture = p.pictureVersion;
        mJpeg = p.jpeg;
        if (!mJpeg) {
            mWriting = false;
            return;
        }
        ws.binary(true);
        ws.async_write(net::buffer(*mJpeg),
                       [self = shared_from_this()](beast::error_code ec, size_t) {
                           if (ec) return;
                           self->mWriting = false;
                           self->push();
                       });
    }

    websocket::stream<beast::tcp_stream> ws;
    Impl& s;
    std::unique_ptr<Slot> mSlot;
    beast::flat_buffer in;
    bool mOpen = false, mWriting = false;
    uint64_t mSentVersion = 0, mSentPicture = 0;
    std::shared_ptr<const std::string> mText, mJpeg;
};

namespace {

/// One HTTP connection: requests one after another (keep-alive), each within the timeout.
struct HttpSession : std::enable_shared_from_this<HttpSession> {
    HttpSession(tcp::socket socket, Impl& server)
        : stream(std::move(socket)), s(server), slot(std::make_unique<Slot>(server)) {
        beast::error_code ec;
        peer = stream.socket().remote_endpoint(ec);
    }

    void read() {
        parser.emplace();
        parser->header_limit(uint32_t(s.opt.maxHeaderBytes));
        parser->body_limit(uint64_t(s.opt.maxBodyBytes));
        stream.expires_after(seconds(s.opt.requestTimeoutS));
        http::async_read(
            stream, buffer, *parser,
            [self = shared_from_this()](beast::error_code ec, size_t) { self->onRead(ec); });
    }

    void onRead(beast::error_code ec) {
        if (ec == http::error::end_of_stream || ec == net::error::eof) return close();
        if (ec == beast::error::timeout) {
            std::lock_guard lock(s.mutex);
            ++s.counters.timeouts;
            return;  // the stream closed itself
        }
        if (ec == http::error::body_limit || ec == http::error::header_limit) {
            {
                std::lock_guard lock(s.mutex);
                ++s.counters.tooLarge;
            }
            Request req;
            req.version(11);
            req.keep_alive(false);
            return send(
                textResponse(req,
                             ec == http::error::body_limit
                                 ? http::status::payload_too_large
                                 : http::status::request_header_fields_too_large,
                             fmt::format("request: larger than {} bytes\n",
                                         ec == http::error::body_limit ? s.opt.maxBodyBytes
                                                                       : s.opt.maxHeaderBytes)),
                true);
        }
        if (ec) {
            if (ec.category() == beast::error_code(http::error::bad_target).category() ||
                ec == http::error::partial_message) {
                {
                    std::lock_guard lock(s.mutex);
                    ++s.counters.badRequests;
                }
                Request req;
                req.version(11);
                return send(textResponse(req, http::status::bad_request,
                                         "request: not a valid HTTP request\n"),
                            true);
            }
            return close();
        }
        Request req = parser->release();
        {
            std::lock_guard lock(s.mutex);
            ++s.counters.requests;
        }
        if (!s.authorized(req)) {
            s.logUnauthorized(req, peer);
            auto res = textResponse(req, http::status::unauthorized,
                                    "unauthorized: the page's address has the token\n");
            res.set(http::field::www_authenticate, "Bearer");
            return send(std::move(res), false);
        }
        if (websocket::is_upgrade(req)) return upgrade(std::move(req));
        send(handle(req), false);
    }

    Response handle(const Request& req) {
        const std::string_view target = req.target();
        const std::string_view path = target.substr(0, target.find('?'));
        const bool get = req.method() == http::verb::get;
        if (path == "/" && get) {
            auto res = textResponse(req, http::status::ok, std::string(remotePage()),
                                    "text/html; charset=utf-8");
            // The page's own script and styles only; nothing from elsewhere.
            res.set("Content-Security-Policy",
                    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                    "img-src 'self' blob:; connect-src 'self'; base-uri 'none'; "
                    "frame-ancestors 'none'");
            res.set("Referrer-Policy", "no-referrer");
            return res;
        }
        if (path == "/api/state") {
            if (get) {
                const auto p = s.snapshot(false);
                return textResponse(req, http::status::ok, p.state ? *p.state : "{}",
                                    "application/json");
            }
            if (req.method() == http::verb::post) return post(req);
        }
        if (path == "/api/frame.jpg" && get) {
            const auto p = s.snapshot(true);
            if (!p.jpeg)
                return textResponse(req, http::status::service_unavailable, "no picture yet\n");
            return textResponse(req, http::status::ok, *p.jpeg, "image/jpeg");
        }
        if (path == "/" || path == "/api/state" || path == "/api/frame.jpg" || path == "/ws")
            return textResponse(req, http::status::method_not_allowed, "method not allowed\n");
        return textResponse(req, http::status::not_found, "not found\n");
    }

    Response post(const Request& req) {
        try {
            // The bounded reader every JSON goes through: depth, values and size are limited.
            Change c = parseChange(parseJson(req.body(), "POST /api/state body"), s.opt.rules);
            bool full = false;
            s.enqueue(std::move(c), &full);
            if (full)
                return textResponse(req, http::status::service_unavailable,
                                    "busy: too many changes waiting for the wall\n");
            uint64_t id = 0;
            {
                std::lock_guard lock(s.mutex);
                id = s.nextId - 1;
            }
            return textResponse(req, http::status::accepted, json{{"accepted", id}}.dump(),
                                "application/json");
        } catch (const std::exception& e) {  // FormatError; nlohmann's own on odd values
            {
                std::lock_guard lock(s.mutex);
                ++s.counters.badRequests;
            }
            return textResponse(req, http::status::bad_request, std::string(e.what()) + "\n");
        }
    }

    void upgrade(Request req) {
        // A browser names the page's origin: it must be this server as the browser reached it
        // (another site's page must not drive the wall with a token it learnt).
        const auto origin = req.find(http::field::origin);
        if (origin != req.end()) {
            const std::string expected = fmt::format("http://{}", req[http::field::host]);
            if (origin->value() != expected) {
                {
                    std::lock_guard lock(s.mutex);
                    ++s.counters.badOrigin;
                }
                spdlog::warn("remote: WebSocket from {} refused: Origin {} is not {}",
                             peer.address().to_string(), std::string(origin->value()), expected);
                return send(textResponse(req, http::status::forbidden, "bad origin\n"), true);
            }
        }
        if (req.target().substr(0, req.target().find('?')) != "/ws")
            return send(textResponse(req, http::status::not_found, "not found\n"), true);
        auto ws = std::make_shared<WsSession>(stream.release_socket(), s, std::move(slot));
        ws->start(std::move(req));
    }

    void send(Response res, bool closeAfter) {
        if (closeAfter) res.keep_alive(false);
        auto sp = std::make_shared<Response>(std::move(res));
        stream.expires_after(seconds(s.opt.requestTimeoutS));
        http::async_write(stream, *sp,
                          [self = shared_from_this(), sp](beast::error_code ec, size_t) {
                              if (ec) return;
                              if (!sp->keep_alive()) return self->close();
                              self->read();
                          });
    }

    void close() {
        beast::error_code ec;
        stream.socket().shutdown(tcp::socket::shutdown_send, ec);
    }

    beast::tcp_stream stream;
    Impl& s;
    std::unique_ptr<Slot> slot;
    tcp::endpoint peer;
    beast::flat_buffer buffer;
    std::optional<http::request_parser<http::string_body>> parser;
};

}  // namespace

RemoteServer::Impl::Impl(RemoteOptions o) : opt(std::move(o)) {
    VOXWALL_CHECK(!opt.token.empty() && opt.maxConnections > 0 && opt.inboxLimit > 0);
    const std::string where = fmt::format("`remote` {}:{}", opt.host, opt.port);
    beast::error_code ec;
    const auto address = net::ip::make_address(opt.host, ec);
    if (ec) throw ValueError(fmt::format("{}: '{}' is not an IP address", where, opt.host));
    const tcp::endpoint endpoint(address, static_cast<unsigned short>(opt.port));
    acceptor.open(endpoint.protocol(), ec);
    if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acceptor.bind(endpoint, ec);
    if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
    if (ec) throw RuntimeError(fmt::format("{}: cannot listen: {}", where, ec.message()));
    boundPort = acceptor.local_endpoint().port();
    accept();
    thread = std::thread([this] { ioc.run(); });
}

RemoteServer::Impl::~Impl() {
    ioc.stop();
    if (thread.joinable()) thread.join();
}

void RemoteServer::Impl::accept() {
    acceptor.async_accept(ioc, [this](beast::error_code ec, tcp::socket sock) {
        if (ec) {
            // Out of file descriptors and the like: try again a little later, never spin.
            spdlog::warn("remote: accept failed: {}", ec.message());
            retry.expires_after(std::chrono::milliseconds(100));
            retry.async_wait([this](beast::error_code) { accept(); });
            return;
        }
        bool refuse = false;
        {
            std::lock_guard lock(mutex);
            refuse = counters.connections >= opt.maxConnections;
            if (refuse) ++counters.refusedConnections;
        }
        if (refuse) {
            beast::error_code ignored;
            sock.close(ignored);
        } else {
            std::make_shared<HttpSession>(std::move(sock), *this)->read();
        }
        accept();
    });
}

void RemoteServer::Impl::enqueue(Change c, bool* full) {
    std::lock_guard lock(mutex);
    *full = inbox.size() >= opt.inboxLimit;
    if (*full) {
        ++counters.dropped;
        return;
    }
    c.id = nextId++;
    c.received = std::chrono::steady_clock::now();
    inbox.push_back(std::move(c));
}

RemoteServer::Impl::Published RemoteServer::Impl::snapshot(bool withJpeg) {
    std::unique_lock lock(mutex);
    if (withJpeg && published.picture && published.jpegVersion != published.pictureVersion) {
        // Encoded here, on the server's thread, outside the lock: the loop may publish meanwhile.
        const auto picture = published.picture;
        const uint64_t version = published.pictureVersion;
        lock.unlock();
        auto jpeg = std::make_shared<const std::string>(encodeJpeg(*picture, opt.jpegQuality));
        lock.lock();
        if (published.pictureVersion == version) {
            published.jpeg = std::move(jpeg);
            published.jpegVersion = version;
        } else {
            Published p = published;
            p.jpeg = std::move(jpeg);
            p.pictureVersion = version;
            return p;
        }
    }
    return published;
}

void RemoteServer::Impl::notifyWebSockets() {
    std::erase_if(websockets, [](const std::weak_ptr<WsSession>& w) { return w.expired(); });
    for (const auto& w : websockets)
        if (auto ws = w.lock()) ws->push();
}

bool RemoteServer::Impl::authorized(const Request& req) const {
    if (const auto q = queryValue(req.target(), "token"); q && sameSecret(*q, opt.token))
        return true;
    const auto auth = req.find(http::field::authorization);
    if (auth == req.end()) return false;
    const std::string_view value = auth->value();
    constexpr std::string_view kBearer = "Bearer ";
    return value.size() > kBearer.size() && value.substr(0, kBearer.size()) == kBearer &&
           sameSecret(value.substr(kBearer.size()), opt.token);
}

void RemoteServer::Impl::logUnauthorized(const Request& req, const tcp::endpoint& peer) {
    uint64_t n = 0;
    {
        std::lock_guard lock(mutex);
        n = ++counters.unauthorized;
    }
    // Every one counted; the first 20 logged, then one in 1000 (a flood must not fill the disk).
    if (n <= 20 || n % 1000 == 0) {
        std::string target(req.target().substr(0, req.target().find('?')));
        if (target.size() > 80) target = target.substr(0, 80) + "...";
        spdlog::warn("remote: 401 for {} {} from {} ({} so far)", std::string(req.method_string()),
                     target, peer.address().to_string(), n);
    }
}

RemoteServer::RemoteServer(RemoteOptions options)
    : mImpl(std::make_unique<Impl>(std::move(options))) {}

RemoteServer::~RemoteServer() = default;

int RemoteServer::port() const {
    return mImpl->boundPort;
}

std::string RemoteServer::url() const {
    return fmt::format("http://{}:{}/?token={}", mImpl->opt.host, mImpl->boundPort,
                       mImpl->opt.token);
}

std::vector<Change> RemoteServer::drain() {
    std::vector<Change> out;
    std::lock_guard lock(mImpl->mutex);
    const size_t n = std::min(mImpl->inbox.size(), mImpl->opt.drainLimit);
    out.reserve(n);
    for (size_t i = 0; i < n; ++i) {
        out.push_back(std::move(mImpl->inbox.front()));
        mImpl->inbox.pop_front();
    }
    return out;
}

void RemoteServer::publish(json state, std::shared_ptr<const render::Image> picture) {
    auto text = std::make_shared<const std::string>(state.dump());
    {
        std::lock_guard lock(mImpl->mutex);
        auto& p = mImpl->published;
        ++p.version;
        p.state = std::move(text);
        if (picture) {
            p.picture = std::move(picture);
            ++p.pictureVersion;
        }
    }
    net::post(mImpl->ioc, [impl = mImpl.get()] { impl->notifyWebSockets(); });
}

RemoteCounters RemoteServer::counters() const {
    std::lock_guard lock(mImpl->mutex);
    return mImpl->counters;
}

}  // namespace voxwall::remote
