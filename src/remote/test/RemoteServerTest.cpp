// RemoteServerTest.cpp — the web remote's server over real sockets on 127.0.0.1: the token,
// the API's answers, and what hostile clients get (huge bodies, slow clients, too many
// connections, a WebSocket flood, a foreign Origin) while a stand-in frame loop keeps draining
// and publishing at its rate.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"
#include "voxwall/remote/RemoteServer.h"
#include "voxwall/test/HttpClient.h"

namespace voxwall::remote {
namespace {

using nlohmann::json;
using namespace voxwall::test;
const std::string kToken = "0123456789abcdef0123456789abcdef";

std::string bearer() {
    return bearerHeader(kToken);
}

RemoteOptions options() {
    RemoteOptions o;
    o.token = kToken;
    o.rules.tfNames = {"gray", "hot"};
    return o;
}

/// A client-to-server WebSocket frame (masked, as a client must), text.
std::string wsFrame(const std::string& payload) {
    std::string f;
    f += char(0x81);
    const unsigned char mask[4] = {1, 2, 3, 4};
    if (payload.size() < 126) {
        f += char(0x80 | payload.size());
    } else {
        f += char(0x80 | 126);
        f += char(payload.size() >> 8);
        f += char(payload.size() & 0xff);
    }
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (size_t i = 0; i < payload.size(); ++i) f += char(payload[i] ^ mask[i % 4]);
    return f;
}
std::string wsUpgrade(const std::string& origin) {
    return "GET /ws?token=" + kToken +
           " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
           (origin.empty() ? "" : "Origin: " + origin + "\r\n") + "\r\n";
}

render::Image picture(uint8_t grey) {
    return render::Image(64, 32, {grey, grey, grey, 255});
}

TEST(RemoteServer, EveryRequestWithoutTheTokenIs401AndChangesNothing) {
    RemoteServer s(options());
    const int port = s.port();
    const std::string post = R"({"zoom": 2})";
    EXPECT_EQ(status(roundTrip(port, request("GET", "/"))), 401);
    EXPECT_EQ(status(roundTrip(port, request("GET", "/api/state?token=wrong"))), 401);
    EXPECT_EQ(status(roundTrip(port, request("POST", "/api/state", "", post))), 401);
    EXPECT_EQ(
        status(roundTrip(port, request("POST", "/api/state?token=" + kToken.substr(1), "", post))),
        401);
    EXPECT_EQ(status(roundTrip(port, request("POST", "/api/state",
                                             "Authorization: Bearer " + kToken + "0\r\n", post))),
              401);
    EXPECT_EQ(status(roundTrip(port, wsUpgrade(""))), 101);  // the right one, for contrast
    const std::string noToken =
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
        "Connection: Upgrade\r\nSec-WebSocket-Key: "
        "dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    EXPECT_EQ(status(roundTrip(port, noToken)), 401);
    EXPECT_TRUE(s.drain().empty());
    EXPECT_EQ(s.counters().unauthorized, 6u);
}

TEST(RemoteServer, ThePageTheStateAndThePicture) {
    RemoteServer s(options());
    const int port = s.port();
    const std::string page = roundTrip(port, request("GET", "/?token=" + kToken));
    EXPECT_EQ(status(page), 200);
    EXPECT_NE(body(page).find("<canvas id=\"wall\""), std::string::npos);
    EXPECT_NE(page.find("Content-Security-Policy: default-src 'none'"), std::string::npos);
    EXPECT_EQ(status(roundTrip(port, request("GET", "/api/frame.jpg", bearer()))), 503);
    s.publish(json{{"view", {{"zoom", 1.5}}}}, std::make_shared<render::Image>(picture(200)));
    const std::string state = roundTrip(port, request("GET", "/api/state", bearer()));
    EXPECT_EQ(status(state), 200);
    EXPECT_EQ(json::parse(body(state))["view"]["zoom"], 1.5);
    const std::string jpeg = body(roundTrip(port, request("GET", "/api/frame.jpg", bearer())));
    ASSERT_GT(jpeg.size(), 100u);
    EXPECT_EQ(uint8_t(jpeg[0]), 0xff);
    EXPECT_EQ(uint8_t(jpeg[1]), 0xd8);
    // Only the page and the API: no path reaches a file.
    EXPECT_EQ(status(roundTrip(port, request("GET", "/etc/passwd?token=" + kToken))), 404);
    EXPECT_EQ(status(roundTrip(port, request("GET", "/../../etc/passwd", bearer()))), 404);
    EXPECT_EQ(status(roundTrip(port, request("DELETE", "/api/state", bearer()))), 405);
}

TEST(RemoteServer, PostsAreCheckedByTheViewFileReaderAndQueued) {
    RemoteServer s(options());
    const int port = s.port();
    auto postBody = [&](const std::string& b) {
        return roundTrip(port, request("POST", "/api/state", bearer(), b));
    };
    const std::string ok = postBody(R"({"zoom": 2, "rotate": [0, 30, 0], "tf": "hot",
        "input": [{"kind": "press", "pos": [0.5, 0.5]}, {"kind": "move", "pos": [0.6, 0.5]}]})");
    EXPECT_EQ(status(ok), 202) << ok;
    EXPECT_EQ(json::parse(body(ok))["accepted"], 1);
    const std::string bad[][2] = {
        {"{\"zoom\": ",
         "POST /api/state body: not valid JSON: parse error at line 1, column 10: syntax error "
         "while parsing value - unexpected end of input; expected '[', '{', or a literal\n"},
        {R"({"zoom": 2, "colour": 1})", "request: unknown key 'colour'\n"},
        {R"({"zoom": -1})", "request: zoom must be a positive number (got -1)\n"},
        {R"({"rotate": [1, 2]})", "request: 'rotate' must be an array of 3 numbers\n"},
        {R"({"tf": "/etc/passwd"})", "request: 'tf' must be one of gray, hot\n"},
        {R"({"channels": [0]})", "request: 'channels' needs a multichannel store\n"},
        {R"({"input": [{"kind": "jump"}]})",
         "request: input[0]: 'kind' must be press, release, move or wheel\n"},
        {"[1, 2]", "request: the body must be a JSON object\n"},
        // The bounded reader of every JSON: nesting past its depth is refused before anything
        // recurses over it.
        {"{\"zoom\": " + std::string(10000, '[') + std::string(10000, ']') + "}",
         "POST /api/state body: JSON nested deeper than 64 levels\n"}};
    for (const auto& [b, message] : bad) {
        const std::string r = postBody(b);
        EXPECT_EQ(status(r), 400) << b;
        EXPECT_EQ(body(r), message);
    }
    const auto changes = s.drain();
    ASSERT_EQ(changes.size(), 1u);
    EXPECT_EQ(changes[0].id, 1u);
    EXPECT_EQ(changes[0].view, json({{"zoom", 2}, {"rotate", {0, 30, 0}}}));
    EXPECT_EQ(changes[0].tf, "hot");
    ASSERT_EQ(changes[0].input.size(), 2u);
    EXPECT_EQ(changes[0].input[1].kind, PointerEvent::Kind::Move);
    EXPECT_DOUBLE_EQ(changes[0].input[1].x, 0.6);
    EXPECT_EQ(s.counters().badRequests, 9u);
}

TEST(RemoteServer, AHugeBodyIsRefusedAtItsHeader) {
    RemoteOptions o = options();
    RemoteServer s(o);
    Conn c(s.port());
    // Announces 1 GB, sends 64 KiB: the answer comes from the header alone, and the server
    // closes the connection instead of reading the rest.
    ASSERT_TRUE(c.send("POST /api/state HTTP/1.1\r\nHost: x\r\n" + bearer() +
                       "Content-Length: 1000000000\r\n\r\n"));
    c.send(std::string(64 << 10, '{'));
    const std::string r = c.receive(5000, true);
    EXPECT_EQ(status(r), 413) << r;
    EXPECT_TRUE(c.closed);
    EXPECT_EQ(s.counters().tooLarge, 1u);
    // A header over the limit: 431.
    const std::string big = roundTrip(
        s.port(),
        request("GET", "/api/state", bearer() + "X-Pad: " + std::string(9000, 'a') + "\r\n"));
    EXPECT_EQ(status(big), 431);
    EXPECT_TRUE(s.drain().empty());
}

TEST(RemoteServer, SlowClientsAreCutOffAndOthersAreServedMeanwhile) {
    RemoteOptions o = options();
    o.requestTimeoutS = 0.3;
    RemoteServer s(o);
    std::vector<std::unique_ptr<Conn>> slow;
    for (int i = 0; i < 10; ++i) {
        slow.push_back(std::make_unique<Conn>(s.port()));
        slow.back()->send("GET /api/state HTTP/1.1\r\nHost: x\r\n");  // never finished
    }
    // Served while the slow ones hang.
    EXPECT_EQ(status(roundTrip(s.port(), request("GET", "/api/state", bearer()))), 200);
    for (auto& c : slow) {
        c->send("X-A: b\r\n");  // a byte now and then does not extend the deadline
        c->receive(10000, true);
        EXPECT_TRUE(c->closed);
    }
    // The server closes the socket before its read handler counts the timeout.
    for (int i = 0; i < 100 && s.counters().timeouts < 10; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(s.counters().timeouts, 10u);
}

TEST(RemoteServer, ConnectionsBeyondTheLimitAreClosedAtOnce) {
    RemoteOptions o = options();
    o.maxConnections = 64;
    RemoteServer s(o);
    // 200 at once, each sending a request and keeping its connection (keep-alive).
    std::vector<std::unique_ptr<Conn>> conns;
    for (int i = 0; i < 200; ++i) conns.push_back(std::make_unique<Conn>(s.port()));
    for (auto& c : conns) c->send(request("GET", "/api/state", bearer()));
    int ok = 0, closed = 0;
    for (auto& c : conns) {
        const std::string r = c->receive();
        ok += status(r) == 200;
        closed += r.empty() && c->closed;
    }
    EXPECT_EQ(ok, 64);
    EXPECT_EQ(closed, 136);
    EXPECT_EQ(s.counters().refusedConnections, 136u);
    conns.clear();
    // Once they are gone, new ones are served again.
    for (int i = 0; i < 50 && s.counters().connections > 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(status(roundTrip(s.port(), request("GET", "/api/state", bearer()))), 200);
}

TEST(RemoteServer, WebSocketOriginIsCheckedAndStateAndPictureArePushed) {
    RemoteServer s(options());
    const int port = s.port();
    EXPECT_EQ(status(roundTrip(port, wsUpgrade("http://evil.example"))), 403);
    EXPECT_EQ(s.counters().badOrigin, 1u);
    Conn c(port);
    c.send(wsUpgrade("http://127.0.0.1"));
    const std::string hello = c.receive();
    ASSERT_EQ(status(hello), 101) << hello;
    s.publish(json{{"frame", 7}}, std::make_shared<render::Image>(picture(90)));
    // A text frame with the state, then a binary one with the JPEG.
    std::string got;
    for (int i = 0; i < 50 && got.find("\xff\xd8") == std::string::npos; ++i)
        got += c.receive(200, true);
    ASSERT_GE(got.size(), 2u);
    EXPECT_EQ(uint8_t(got[0]), 0x81);
    EXPECT_NE(got.find(R"({"frame":7})"), std::string::npos);
    EXPECT_NE(got.find("\xff\xd8"), std::string::npos);
    // A change over the socket reaches the inbox like a POST.
    c.send(wsFrame(R"({"input": [{"kind": "wheel", "notches": 1.5}]})"));
    std::vector<Change> changes;
    for (int i = 0; i < 100 && changes.empty(); ++i) {
        changes = s.drain();
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(changes.size(), 1u);
    EXPECT_DOUBLE_EQ(changes[0].input.at(0).notches, 1.5);
    // A message nested past the JSON reader's depth is counted and dropped; the socket lives on.
    const uint64_t bad = s.counters().badRequests;
    c.send(wsFrame(std::string(1000, '[') + std::string(1000, ']')));
    c.send(wsFrame(R"({"zoom": 3})"));
    changes.clear();
    for (int i = 0; i < 100 && changes.empty(); ++i) {
        changes = s.drain();
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(changes.size(), 1u);
    EXPECT_EQ(changes[0].view, json({{"zoom", 3}}));
    EXPECT_EQ(s.counters().badRequests, bad + 1);
}

/// The CPU time this thread has used, in seconds.
double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// A stand-in for the viewer's loop: drain, publish (a picture every other frame), a fixed
/// amount of "drawing" work, then a wait (a 60 fps loop); counts its frames, the wall time spent
/// in the server's calls, and its thread's CPU time (all of it, and in the server's calls).
struct Loop {
    explicit Loop(RemoteServer& s) : server(s), thread([this] { run(); }) {}
    ~Loop() {
        stop = true;
        thread.join();
    }
    void run() {
        const auto pic = std::make_shared<render::Image>(picture(120));
        std::vector<uint32_t> canvas(4096, 1);  // 16 KiB: the draw stays in the core's cache
        while (!stop) {
            const auto t0 = std::chrono::steady_clock::now();
            const double c0 = threadCpuSeconds();
            const auto changes = server.drain();
            maxDrained = std::max(maxDrained.load(), changes.size());
            server.publish(json{{"frame", frames.load()}}, frames % 2 ? pic : nullptr);
            const double c1 = threadCpuSeconds();
            inServer = inServer +
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            inServerCpu = inServerCpu + (c1 - c0);
            // The same work every frame: what a frame costs the loop's own CPU without a server.
            uint32_t x = uint32_t(frames.load()) | 1u;
            for (int pass = 0; pass < 300; ++pass)
                for (auto& v : canvas) {
                    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
                    v += x;
                }
            sink = canvas[x % canvas.size()];
            cpu = threadCpuSeconds();
            std::this_thread::sleep_for(std::chrono::milliseconds(12));
            ++frames;
        }
    }
    RemoteServer& server;
    std::atomic<bool> stop{false};
    std::atomic<int> frames{0};
    std::atomic<size_t> maxDrained{0};
    std::atomic<double> inServer{0};     ///< wall seconds spent in drain() and publish()
    std::atomic<double> inServerCpu{0};  ///< the loop thread's CPU seconds in them
    std::atomic<double> cpu{0};          ///< the loop thread's CPU seconds in all
    std::atomic<uint32_t> sink{0};
    std::thread thread;
};

TEST(RemoteServer, HostileClientsDoNotSlowTheFrameLoop) {
    RemoteOptions o = options();
    o.requestTimeoutS = 0.5;
    RemoteServer s(o);
    const int port = s.port();
    Loop loop(s);
    struct Rate {
        double fps;          ///< frames a second (wall clock: this machine's load shows in it)
        double perCpu;       ///< frames per CPU second of the loop's thread
        double serverShare;  ///< the part of the wall time in the server's calls
        double serverCpu;    ///< the part of the loop thread's CPU time in the server's calls
    };
    auto measure = [&](double seconds) {
        const int f0 = loop.frames;
        const double s0 = loop.inServer, sc0 = loop.inServerCpu, c0 = loop.cpu;
        const auto t0 = std::chrono::steady_clock::now();
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
        const double dt =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double dc = loop.cpu - c0;
        return Rate{(loop.frames - f0) / dt, (loop.frames - f0) / dc, (loop.inServer - s0) / dt,
                    (loop.inServerCpu - sc0) / dc};
    };
    const Rate quiet = measure(1.0);

    // The WebSocket flooder connects and is heard before the others start: under load the
    // connection bound could otherwise refuse its upgrade, and the flood would never happen.
    auto ws = std::make_unique<Conn>(port);
    ws->send(wsUpgrade(""));
    ASSERT_EQ(status(ws->receive()), 101);
    ws->send(wsFrame(R"({"zoom": 1.1})"));
    for (const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
         s.counters().wsMessages == 0 && std::chrono::steady_clock::now() < end;)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_GT(s.counters().wsMessages, 0u);

    std::atomic<bool> attacking{true};
    std::vector<std::thread> attackers;
    attackers.emplace_back([&] {  // slow-loris
        std::vector<std::unique_ptr<Conn>> c;
        while (attacking) {
            if (c.size() < 40) c.push_back(std::make_unique<Conn>(port));
            c.back()->send("GET / HTTP/1.1\r\n");
            std::this_thread::sleep_for(std::chrono::milliseconds(20));  // each lives 0.8 s
            if (c.size() >= 40) c.erase(c.begin());
        }
    });
    attackers.emplace_back([&] {  // bad requests, wrong tokens, huge bodies
        for (int i = 0; attacking; ++i) {
            roundTrip(port, i % 3 == 0   ? request("POST", "/api/state", bearer(), "{\"zoom\":")
                            : i % 3 == 1 ? request("GET", "/api/state?token=nope")
                                         : "POST /api/state HTTP/1.1\r\nContent-Length: "
                                           "1000000000\r\n\r\n" +
                                               std::string(4096, 'x'));
            std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
    });
    attackers.emplace_back(
        [&, c = std::move(ws)] {  // a WebSocket flood of valid and invalid changes
            const std::string good = wsFrame(R"({"zoom": 1.1})"), bad = wsFrame("not json");
            while (attacking) {
                std::string burst;
                for (int i = 0; i < 100; ++i) burst += i % 2 ? good : bad;
                if (!c->send(burst)) break;
                c->receive(0, true);  // the pushes, so the server's writes complete
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
        });
    attackers.emplace_back([&] {  // 200 concurrent requests, over and over
        while (attacking) {
            std::vector<std::unique_ptr<Conn>> conns;
            for (int i = 0; i < 200; ++i) conns.push_back(std::make_unique<Conn>(port));
            for (auto& c : conns) c->send(request("GET", "/api/frame.jpg", bearer()));
            for (auto& c : conns) c->receive(2000);
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    });
    const Rate attacked = measure(1.5);
    attacking = false;
    for (auto& t : attackers) t.join();

    // The attackers run on this machine's cores beside the loop (a real attacker's CPU is
    // elsewhere), so the loop's wall-clock rate says more about the machine's load than about the
    // server. Counted in the loop thread's own CPU time, which other processes' and the
    // attackers' threads do not take from it, the loop keeps its rate: frames per CPU second
    // within 10 % of the quiet rate, and under 10 % of its CPU in the server's calls. Blocking
    // in those calls (a lock the server holds) costs no CPU: under 10 % of the wall time is spent
    // in them. And it never takes more than drainLimit changes a frame.
    EXPECT_GT(attacked.perCpu, 0.9 * quiet.perCpu)
        << "quiet " << quiet.perCpu << ", attacked " << attacked.perCpu << " frames/CPU s";
    EXPECT_LT(attacked.serverCpu, 0.1);
    EXPECT_LT(attacked.serverShare, 0.1)
        << "quiet " << quiet.fps << " fps, attacked " << attacked.fps << " fps";
    EXPECT_LE(loop.maxDrained.load(), o.drainLimit);
    const RemoteCounters n = s.counters();
    EXPECT_GT(n.wsMessages, 0u);
    EXPECT_GT(n.badRequests, 0u);
    EXPECT_GT(n.unauthorized, 0u);
    EXPECT_GT(n.tooLarge, 0u);
    EXPECT_GT(n.timeouts, 0u);
    std::printf(
        "frame loop: %.1f fps quiet, %.1f fps attacked; %.1f / %.1f frames per CPU second; in "
        "the server's calls %.2f%% / %.2f%% of the time, %.2f%% / %.2f%% of the CPU\n",
        quiet.fps, attacked.fps, quiet.perCpu, attacked.perCpu, 100 * quiet.serverShare,
        100 * attacked.serverShare, 100 * quiet.serverCpu, 100 * attacked.serverCpu);
    // And the server still answers.
    EXPECT_EQ(status(roundTrip(port, request("GET", "/api/state", bearer()))), 200);
}

TEST(RemoteServer, ATakenPortIsOneLine) {
    RemoteServer a(options());
    RemoteOptions o = options();
    o.port = a.port();
    try {
        RemoteServer b(o);
        FAIL() << "listened twice on one port";
    } catch (const RuntimeError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(
                      "`remote` 127.0.0.1:" + std::to_string(o.port) + ": cannot listen: ", 0),
                  0u)
            << e.what();
    }
}

TEST(RemoteServer, TokensAreRandom) {
    const std::string a = randomToken(), b = randomToken();
    EXPECT_EQ(a.size(), 32u);
    EXPECT_NE(a, b);
    EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
}

}  // namespace
}  // namespace voxwall::remote
