// voxwall/test/ViewLog.h — reading `voxwall view --log` files and screenshots in tests (test
// support, header-only): the JSON lines, events of one type, bytes read per refinement, and how
// much of a picture is neither background nor bezel.
#pragma once

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "voxwall/render/Image.h"

namespace voxwall::test {

using nlohmann::json;

inline std::vector<json> readLog(const std::string& path) {
    std::vector<json> events;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line))
        if (!line.empty()) events.push_back(json::parse(line));
    return events;
}

inline std::vector<json> ofType(const std::vector<json>& log, const std::string& type) {
    std::vector<json> out;
    for (const auto& e : log)
        if (e["event"] == type) out.push_back(e);
    return out;
}

/// Bytes read by the refinement steps of each refinement (1 = the start-up view).
inline std::map<int, uint64_t> bytesPerRefinement(const std::vector<json>& log) {
    std::map<int, uint64_t> bytes;
    for (const auto& e : ofType(log, "refine"))
        bytes[e["refinement"].get<int>()] += e["stats"]["bytesRead"].get<uint64_t>();
    return bytes;
}

/// Fraction of pixels that are neither the black background nor the bezel grey.
inline double contentFraction(const render::Image& img) {
    int64_t n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.at(x, y);
            const bool bezel = p[0] == 58 && p[1] == 58 && p[2] == 62;
            if (!bezel && std::max({p[0], p[1], p[2]}) > 40) ++n;
        }
    return double(n) / (double(img.width) * img.height);
}

/// The viewer tests' --script: refine the start-up view, drag, reset, the same drag again, each
/// followed by waiting until idle; then `more` (further events, each followed by a comma) and
/// quit.
inline std::string viewSessionScript(const std::string& more = "") {
    return R"({"events": [
  {"type": "wait", "until": "idle", "timeout": 60},
  {"type": "drag", "from": [0.5, 0.55], "to": [0.5, 0.3], "frames": 6},
  {"type": "wait", "until": "idle", "timeout": 60},
  {"type": "key", "key": "r"},
  {"type": "wait", "until": "idle", "timeout": 60},
  {"type": "drag", "from": [0.5, 0.55], "to": [0.5, 0.3], "frames": 6},
  {"type": "wait", "until": "idle", "timeout": 60},
)" + more + R"(
  {"type": "quit"}
]})";
}

/// The run of the viewer tests (refine, drag, reset, the same drag again) with the cache on
/// and no prefetch: the drag reads new bricks; the reset view and the same drag again read fewer
/// (every brick is still cached), served as cache hits.
inline void expectTheCacheServesTheReturn(const std::vector<json>& log) {
    const auto bytes = bytesPerRefinement(log);
    ASSERT_EQ(bytes.size(), 4u);
    EXPECT_GT(bytes.at(1), 0u);
    EXPECT_GT(bytes.at(2), 0u) << "the drag should bring new bricks into view";
    EXPECT_LT(bytes.at(3), bytes.at(1));
    EXPECT_LT(bytes.at(4), bytes.at(2));
    uint64_t hits4 = 0;
    for (const auto& e : ofType(log, "refine"))
        if (e["refinement"] == 4) hits4 += e["stats"]["cacheHits"].get<uint64_t>();
    EXPECT_GT(hits4, 0u);
    EXPECT_TRUE(ofType(log, "prefetch").empty());
}

}  // namespace voxwall::test
