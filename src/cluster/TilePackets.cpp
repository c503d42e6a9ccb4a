// TilePackets.cpp — header + pixels, no copies beyond the one into the message.
#include "TilePackets.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include <nlohmann/json.hpp>

#include "voxwall/core/Error.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/node/TileLoader.h"

namespace voxwall::cluster {

namespace {

nlohmann::json readStatsJson(const store::ReadStats& s) {
    return {s.bytesRead, s.bricksRead, s.bricksEmpty, s.cacheHits, s.cacheMisses};
}

store::ReadStats readStatsFromJson(const nlohmann::json& j) {
    store::ReadStats s;
    s.bytesRead = j.at(0);
    s.bricksRead = j.at(1);
    s.bricksEmpty = j.at(2);
    s.cacheHits = j.at(3);
    s.cacheMisses = j.at(4);
    return s;
}

}  // namespace

std::string packTiles(const std::vector<TilePacket>& tiles, const NodeStats& stats) {
    nlohmann::json h = nlohmann::json::array();
    size_t pixels = 0;
    for (const auto& p : tiles) {
        const auto& f = p.frame;
        nlohmann::json t{{"col", f.col},
                         {"row", f.row},
                         {"fallback", f.fallback},
                         {"finest", f.finest},
                         {"voxels", f.voxels},
                         {"load_ms", f.loadMs},
                         {"upload_ms", f.uploadMs},
                         {"clip_ms", f.clipMs},
                         {"render_ms", f.renderMs},
                         {"read_ms", f.readMs},
                         {"warnings", f.warnings},
                         {"w", f.image.width},
                         {"h", f.image.height},
                         {"full_w", p.width},
                         {"full_h", p.height}};
        t["level"] = f.level ? nlohmann::json(*f.level) : nlohmann::json(nullptr);
        if (f.box)
            t["box"] = {f.box->lo.x, f.box->lo.y, f.box->lo.z,
                        f.box->hi.x, f.box->hi.y, f.box->hi.z};
        h.push_back(std::move(t));
        pixels += f.image.rgba.size();
    }
    const std::string header = nlohmann::json{
        {"tiles", std::move(h)},
        {"node",
         {{"refine", readStatsJson(stats.refine)},
          {"prefetch", readStatsJson(stats.prefetch)},
          {"cache", {stats.cacheBytes, stats.cacheLimit, stats.evictions}},
          {"steps", stats.refineSteps},
          {"loading", stats.loading},
          {"prefetching", stats.prefetching},
          {"cache_full", stats.cacheFull},
          {"fallback_level",
           stats.fallbackLevel}}}}.dump();
    const uint32_t n = uint32_t(header.size());
    std::string out;
    out.reserve(4 + header.size() + pixels);
    out.append(reinterpret_cast<const char*>(&n), 4);
    out += header;
    for (const auto& p : tiles)
        out.append(reinterpret_cast<const char*>(p.frame.image.rgba.data()),
                   p.frame.image.rgba.size());
    return out;
}

FrameTiles unpackTiles(std::string_view bytes, int rank, const std::string& host) {
    auto bad = [&](const std::string& why) {
        return FormatError(
            fmt::format("tiles from rank {} (host {}) are malformed: {}", rank, host, why));
    };
    if (bytes.size() < 4) throw bad("short message");
    uint32_t n;
    std::memcpy(&n, bytes.data(), 4);
    if (4 + size_t(n) > bytes.size()) throw bad("short header");
    FrameTiles out;
    size_t at = 4 + n;
    try {
        const auto header =
            parseJson(bytes.substr(4, n), fmt::format("tiles from rank {} (host {})", rank, host));
        const auto& node = header.at("node");
        out.nodes.refine = readStatsFromJson(node.at("refine"));
        out.nodes.prefetch = readStatsFromJson(node.at("prefetch"));
        out.nodes.cacheBytes = node.at("cache").at(0);
        out.nodes.cacheLimit = node.at("cache").at(1);
        out.nodes.evictions = node.at("cache").at(2);
        out.nodes.refineSteps = node.at("steps");
        out.nodes.loading = node.at("loading");
        out.nodes.prefetching = node.at("prefetching");
        out.nodes.cacheFull = node.at("cache_full");
        out.nodes.fallbackLevel = node.at("fallback_level");
        for (const auto& t : header.at("tiles")) {
            TilePacket p;
            p.rank = rank;
            p.host = host;
            p.width = t.at("full_w");
            p.height = t.at("full_h");
            auto& f = p.frame;
            f.col = t.at("col");
            f.row = t.at("row");
            f.fallback = t.at("fallback");
            f.finest = t.at("finest");
            f.voxels = t.at("voxels");
            f.loadMs = t.at("load_ms");
            f.uploadMs = t.at("upload_ms");
            f.clipMs = t.at("clip_ms");
            f.renderMs = t.at("render_ms");
            f.readMs = t.at("read_ms");
            f.warnings = t.at("warnings").get<std::vector<std::string>>();
            if (!t.at("level").is_null()) f.level = t["level"].get<int>();
            if (t.contains("box")) {
                const auto& b = t["box"];
                f.box = Box3i{{b[0], b[1], b[2]}, {b[3], b[4], b[5]}};
            }
            const int w = t.at("w"), hgt = t.at("h");
            const size_t len = size_t(w) * size_t(hgt) * 4;
            if (at + len > bytes.size()) throw bad("short pixels");
            f.image.width = w;
            f.image.height = hgt;
            f.image.rgba.assign(reinterpret_cast<const uint8_t*>(bytes.data() + at),
                                reinterpret_cast<const uint8_t*>(bytes.data() + at + len));
            at += len;
            out.tiles.push_back(std::move(p));
        }
    } catch (const nlohmann::json::exception& e) {
        throw bad(e.what());
    }
    return out;
}

}  // namespace voxwall::cluster
