#include "voxwall/store/Manifest.h"

#include <fcntl.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <span>
#include <unordered_set>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/core/Utf8.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/OctantPath.h"

namespace voxwall::store {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json vecJson(Vec3i v) {
    return json::array({v.x, v.y, v.z});
}

// Strict readers: a manifest is a file like any other, so 3.7 is not a level, -1 is not a byte
// count and null is not a list of bricks (nlohmann's get<> would convert all of them silently).
int64_t intValue(const json& v, const std::string& what, const fs::path& where) {
    if (!v.is_number_integer() ||
        (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)))
        fail<FormatError>(where, "'{}' must be an integer below 2^63, got {}", what, v.dump());
    return v.get<int64_t>();
}

int64_t intFrom(const json& j, const char* key, int64_t lo, int64_t hi, const fs::path& where) {
    const int64_t v = intValue(j.at(key), key, where);
    if (v < lo || v > hi) fail<FormatError>(where, "'{}' is {}, must be {}..{}", key, v, lo, hi);
    return v;
}

uint32_t uintFrom(const json& j, const char* key, uint32_t dflt, const fs::path& where) {
    if (!j.contains(key)) return dflt;
    return uint32_t(intFrom(j, key, 0, UINT32_MAX, where));
}

Vec3i vecFrom(const json& j, const char* key, const fs::path& where) {
    const json& a = j.at(key);
    if (!a.is_array() || a.size() != 3)
        fail<FormatError>(where, "'{}' must be an array of 3 integers", key);
    return {intValue(a[0], key, where), intValue(a[1], key, where), intValue(a[2], key, where)};
}

bool printableName(const std::string& s) {
    if (s.empty() || s.size() > kMaxChannelName) return false;
    for (unsigned char ch : s)
        if (ch < 0x20 || ch == 0x7f) return false;
    return true;
}

/// The channel count an interpretation needs (0: any).
int requiredChannels(io::Interpretation interpretation) {
    switch (interpretation) {
        case io::Interpretation::Grey:
            return 1;
        case io::Interpretation::Rgb:
            return 3;
        case io::Interpretation::Rgba:
            return 4;
        case io::Interpretation::Multichannel:
            break;
    }
    return 0;
}

// One level above the bricks listed brick by brick (format_version 3-4, and the files layout):
// each brick on its level's grid once, in grid order, its size bounded by what its samples can
// code to.
UpperLevel parseUpperBricks(const Manifest& m, int level, const json& jb, const fs::path& where) {
    const Vec3i grid = m.upperGrid(level);
    const Vec3i d = m.levelDims(level);
    if (!jb.is_array() || jb.size() > uint64_t(grid.product()))
        fail<FormatError>(where, "level {}: 'bricks' must be an array of at most {}", level,
                          grid.product());
    const uint32_t maxv = sampleMax(m.sampleType);
    const uint64_t nch = uint64_t(m.channelCount());
    const uint64_t headerBytes = BrickHeader::headerBytes(0, int(nch));
    UpperLevel u;
    int64_t last = -1;
    for (const auto& r : jb) {
        if (!r.is_object()) fail<FormatError>(where, "level {}: a brick is not an object", level);
        UpperBrick b;
        b.index = vecFrom(r, "index", where);
        for (int a = 0; a < 3; ++a)
            if (b.index[a] < 0 || b.index[a] >= grid[a])
                fail<FormatError>(where, "level {}: brick {} is outside the grid {}", level,
                                  toString(b.index), toString(grid));
        const int64_t linear = (b.index.z * grid.y + b.index.y) * grid.x + b.index.x;
        if (linear <= last)
            fail<FormatError>(where, "level {}: brick {} is listed twice or out of order", level,
                              toString(b.index));
        last = linear;
        const Vec3i lo{b.index.x * kUpperBrickSize.x, b.index.y * kUpperBrickSize.y,
                       b.index.z * kUpperBrickSize.z};
        b.box = intersect({lo, lo + kUpperBrickSize}, {{0, 0, 0}, d});
        b.bytes = uint64_t(
            intFrom(r, "bytes", int64_t(headerBytes), int64_t(m.maxUpperBrickBytes(b.box)), where));
        b.minValue = uint32_t(intFrom(r, "min", 0, maxv, where));
        b.maxValue = uint32_t(intFrom(r, "max", b.minValue, maxv, where));
        u.bricks.push_back(b);
    }
    summarizeUpperLevel(u);
    return u;
}

// One packed level (format_version 5): its totals, bounded by its grid; the bricks are in its
// file's index (BrickIndex::upperBricks checks them against these totals).
UpperLevel parseUpperTotals(const Manifest& m, int level, const json& l, const fs::path& where) {
    const Vec3i grid = m.upperGrid(level);
    const uint32_t maxv = sampleMax(m.sampleType);
    UpperLevel u;
    u.stored = uint64_t(intFrom(l, "bricks", 0, grid.product(), where));
    // Every brick is at least a header, at most what the grid's largest brick can code to.
    const Box3i full{{0, 0, 0}, kUpperBrickSize};
    const uint64_t least = u.stored * BrickHeader::headerBytes(0, m.channelCount());
    const auto most = mulChecked(int64_t(u.stored), int64_t(m.maxUpperBrickBytes(full)));
    u.bytes = uint64_t(intFrom(l, "bytes", int64_t(least), most.value_or(INT64_MAX), where));
    u.minValue = uint32_t(intFrom(l, "min", 0, maxv, where));
    u.maxValue = uint32_t(intFrom(l, "max", u.minValue, maxv, where));
    if (u.stored == 0 && (u.minValue != 0 || u.maxValue != 0))
        fail<FormatError>(where, "level {}: no stored bricks, yet a value range {}..{}", level,
                          u.minValue, u.maxValue);
    return u;
}

// Levels above the bricks: exactly the levels upperLevelCount says (a store has all or none).
void parseUpperLevels(Manifest& m, const json& ul, const fs::path& where) {
    if (m.formatVersion < kFormatVersionUpper)
        fail<FormatError>(where, "'upper_levels' needs format_version {}, this store is {}",
                          kFormatVersionUpper, m.formatVersion);
    if (!ul.is_object() || vecFrom(ul, "brick_size", where) != kUpperBrickSize)
        fail<FormatError>(where, "'upper_levels' must have brick_size {}",
                          toString(kUpperBrickSize));
    m.topVoxels = uint64_t(intFrom(ul, "top_voxels", 1, kMaxVoxels, where));
    const json& lv = ul.at("levels");
    const int want = upperLevelCount(m.dims, m.levels, m.topVoxels);
    if (!lv.is_array() || lv.size() != size_t(want))
        fail<FormatError>(where,
                          "'upper_levels' must list {} levels for dims {}, {} levels and "
                          "top_voxels {}",
                          want, toString(m.dims), m.levels, m.topVoxels);
    for (size_t i = 0; i < lv.size(); ++i) {
        const int level = m.levels + 1 + int(i);
        if (!lv[i].is_object()) fail<FormatError>(where, "level {}: not an object", level);
        // A packed level's "bricks" is a count; a listed level's is the list.
        m.upperLevels.push_back(m.upperPacked()
                                    ? parseUpperTotals(m, level, lv[i], where)
                                    : parseUpperBricks(m, level, lv[i].at("bricks"), where));
    }
}

}  // namespace

int upperLevelCount(Vec3i dims, int levels, uint64_t topVoxels) {
    int n = 0;
    while (uint64_t(ceilDiv(dims, int64_t{1} << (levels + n)).product()) >
           std::max<uint64_t>(topVoxels, 1))
        ++n;
    return n;
}

fs::path upperBrickFileName(int level, Vec3i i) {
    return fs::path("bricks") / fmt::format("u{}-{}-{}-{}.vxb", level, i.x, i.y, i.z);
}

std::string colourText(const std::array<uint8_t, 3>& rgb) {
    return fmt::format("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
}

std::optional<std::array<uint8_t, 3>> parseColour(std::string_view t) {
    if (t.size() != 7 || t[0] != '#') return std::nullopt;
    auto hex = [](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        return -1;
    };
    std::array<uint8_t, 3> rgb{};
    for (size_t i = 0; i < 3; ++i) {
        const int hi = hex(t[1 + 2 * i]), lo = hex(t[2 + 2 * i]);
        if (hi < 0 || lo < 0) return std::nullopt;
        rgb[i] = uint8_t(hi * 16 + lo);
    }
    return rgb;
}

Box3i Manifest::brickBox(Vec3i idx) const {
    const Vec3i lo{idx.x * brickSize.x, idx.y * brickSize.y, idx.z * brickSize.z};
    return intersect({lo, lo + brickSize}, volumeBox());
}

const char* layoutName(BrickLayout layout) {
    return layout == BrickLayout::Shards ? "shards" : "files";
}

void summarizeUpperLevel(UpperLevel& u) {
    u.stored = u.bricks.size();
    u.bytes = 0;
    u.minValue = u.bricks.empty() ? 0 : UINT32_MAX;
    u.maxValue = 0;
    for (const auto& b : u.bricks) {
        u.bytes += b.bytes;
        u.minValue = std::min(u.minValue, b.minValue);
        u.maxValue = std::max(u.maxValue, b.maxValue);
    }
}

uint64_t Manifest::bytesStored() const {
    uint64_t n = layout == BrickLayout::Shards ? sharded.levelBytes.at(0) : 0;
    for (const auto& b : bricks) n += b.fileBytes();
    for (const auto& u : upperLevels) n += u.bytes;
    return n;
}

uint64_t Manifest::bytesForLevel(int level) const {
    uint64_t n = 0;
    if (isUpperLevel(level)) return upperLevel(level).bytes;
    if (layout == BrickLayout::Shards) return sharded.levelBytes.at(size_t(level));
    for (const auto& b : bricks) n += b.prefixBytes.at(size_t(level));
    return n;
}

uint64_t Manifest::upperFileBytes(int level) const {
    const UpperLevel& u = upperLevel(level);
    return u.stored == 0 ? 0 : u.bytes + u.stored * kUpperRecordBytes + kUpperFooter;
}

uint64_t Manifest::filesStored() const {
    uint64_t n = layout == BrickLayout::Shards ? sharded.shards + 1 : bricks.size();
    for (const auto& u : upperLevels) n += upperPacked() ? (u.stored > 0 ? 1 : 0) : u.stored;
    return n;
}

uint64_t Manifest::storedBricks() const {
    return layout == BrickLayout::Shards ? sharded.bricks : bricks.size();
}

uint32_t Manifest::valueMax() const {
    uint32_t hi = layout == BrickLayout::Shards ? sharded.maxValue : 0;
    for (const auto& b : bricks) hi = std::max(hi, b.maxValue);
    return hi;
}

uint64_t Manifest::indexBytes() const {
    if (layout != BrickLayout::Shards) return 0;
    uint64_t n = kShardTableHeader + sharded.shards * (kShardTableEntry + kShardFooter) +
                 sharded.bricks * shardRecordBytes(levels, channelCount());
    if (upperPacked())
        for (const auto& u : upperLevels)
            if (u.stored > 0) n += u.stored * kUpperRecordBytes + kUpperFooter;
    return n;
}

json Manifest::toJson() const {
    json j;
    j["format"] = "voxwall-store";
    // Single-channel stores stay version 1 (voxwall before channels reads them), stores of
    // several channels 2; only a store with levels above the bricks needs a reader that has them.
    j["format_version"] = layout == BrickLayout::Shards
                              ? std::max(formatVersion, kFormatVersionShards)
                          : !upperLevels.empty() ? kFormatVersionUpper
                          : channels.size() == 1 ? kFormatVersionSingle
                                                 : kFormatVersionChannels;
    j["dims"] = vecJson(dims);
    j["sample_type"] = std::string(sampleTypeName(sampleType));
    j["spacing"] = spacing;
    j["depth"] = depth;
    j["levels"] = levels;
    j["brick_size"] = vecJson(brickSize);
    j["background"] = background;
    j["threshold"] = threshold;
    j["max_error"] = maxError;
    json m;
    m["slope"] = mapping.slope;
    m["intercept"] = mapping.intercept;
    m["original_type"] = mapping.originalType;
    if (mapping.window) m["window"] = *mapping.window;
    j["value_mapping"] = m;
    json ch = json::array();
    for (const auto& c : channels)
        ch.push_back({{"name", c.name}, {"colour", colourText(c.colour)}});
    j["channels"] = std::move(ch);
    j["interpretation"] = io::toString(interpretation);
    j["colour_transform"] = rct ? "rct" : "none";
    j["source"] = source;
    if (layout == BrickLayout::Shards) {
        j["layout"] = {{"kind", "shards"},
                       {"shard_depth", sharded.shardDepth},
                       {"shards", sharded.shards},
                       {"bricks", sharded.bricks},
                       {"min", sharded.minValue},
                       {"max", sharded.maxValue},
                       {"level_bytes", sharded.levelBytes}};
    } else {
        json arr = json::array();
        for (const auto& b : bricks) {
            json r = {{"path", b.path},
                      {"min", b.minValue},
                      {"max", b.maxValue},
                      {"prefix_bytes", b.prefixBytes}};
            if (channels.size() > 1) {
                r["channel_min"] = b.channelMin;
                r["channel_max"] = b.channelMax;
            }
            arr.push_back(std::move(r));
        }
        j["bricks"] = std::move(arr);
    }
    if (!upperLevels.empty()) {
        json levelsJson = json::array();
        for (const auto& u : upperLevels) {
            if (upperPacked()) {  // the bricks are in the level's file
                levelsJson.push_back({{"bricks", u.stored},
                                      {"bytes", u.bytes},
                                      {"min", u.minValue},
                                      {"max", u.maxValue}});
                continue;
            }
            json ub = json::array();
            for (const auto& b : u.bricks)
                ub.push_back({{"index", vecJson(b.index)},
                              {"bytes", b.bytes},
                              {"min", b.minValue},
                              {"max", b.maxValue}});
            levelsJson.push_back({{"bricks", std::move(ub)}});
        }
        j["upper_levels"] = {{"brick_size", vecJson(kUpperBrickSize)},
                             {"top_voxels", topVoxels},
                             {"levels", std::move(levelsJson)}};
    }
    return j;
}

namespace {

// The fields every store has: format, version, geometry, levels and coding.
void parseGeometry(Manifest& m, const json& j, const fs::path& where) {
    if (!j.is_object() || j.value("format", "") != "voxwall-store")
        fail<FormatError>(where, "not a voxwall store manifest");
    m.formatVersion = int(intFrom(j, "format_version", 0, INT32_MAX, where));
    if (m.formatVersion < kFormatVersionSingle || m.formatVersion > kFormatVersion)
        fail<FormatError>(where,
                          "store format version {} is not supported (this voxwall reads {} "
                          "to {})",
                          m.formatVersion, kFormatVersionSingle, kFormatVersion);
    m.dims = vecFrom(j, "dims", where);
    checkDims(where, m.dims, "dims");
    const json& st = j.at("sample_type");
    const auto t = st.is_string() ? parseSampleType(st.get<std::string>()) : std::nullopt;
    if (!t) fail<FormatError>(where, "unknown sample_type {}", st.dump());
    m.sampleType = *t;
    const json& sp = j.at("spacing");
    if (!sp.is_array() || sp.size() != 3)
        fail<FormatError>(where, "'spacing' must be an array of 3 numbers");
    for (size_t a = 0; a < 3; ++a) {
        if (!sp[a].is_number() || !std::isfinite(sp[a].get<double>()) || !(sp[a].get<double>() > 0))
            fail<FormatError>(where, "'spacing' {} must be 3 finite numbers above 0", sp.dump());
        m.spacing[a] = sp[a].get<double>();
    }
    m.depth = int(intFrom(j, "depth", 0, kMaxDepth, where));
    m.levels = int(intFrom(j, "levels", 0, kMaxLevels, where));
    m.brickSize = vecFrom(j, "brick_size", where);
    checkDims(where, m.brickSize, "brick_size");
    if (brickSizeFor(m.dims, m.depth, m.levels) != m.brickSize)
        fail<FormatError>(where, "brick_size {} disagrees with dims, depth and levels",
                          toString(m.brickSize));
    m.background = uintFrom(j, "background", 0, where);
    m.threshold = uintFrom(j, "threshold", 0, where);
    m.maxError = uintFrom(j, "max_error", 0, where);
    if (j.contains("value_mapping")) {
        const auto& vm = j["value_mapping"];
        m.mapping.slope = vm.value("slope", 1.0);
        m.mapping.intercept = vm.value("intercept", 0.0);
        m.mapping.originalType = vm.value("original_type", "");
        if (vm.contains("window")) m.mapping.window = vm["window"].get<std::array<double, 2>>();
    }
    m.source = j.value("source", json::object());
}

// "channels": names and colours (a manifest without them is one grey channel).
void parseChannels(Manifest& m, const json& j, const fs::path& where) {
    if (j.contains("channels")) {
        const json& ch = j["channels"];
        if (!ch.is_array() || ch.empty() || ch.size() > size_t(kMaxStoreChannels))
            fail<FormatError>(where, "'channels' must be an array of 1..{} channels",
                              kMaxStoreChannels);
        m.channels.clear();
        for (const auto& c : ch) {
            if (!c.is_object() || !c.contains("name") || !c["name"].is_string() ||
                !c.contains("colour") || !c["colour"].is_string())
                fail<FormatError>(where,
                                  "a channel must be {{\"name\": text, \"colour\": \"#rrggbb\"}}");
            StoreChannel sc;
            sc.name = c["name"].get<std::string>();
            if (!printableName(sc.name))
                fail<FormatError>(where,
                                  "channel name {} must be 1..{} bytes without control "
                                  "characters",
                                  utf8Prefix(c["name"].dump(), 80), kMaxChannelName);
            const auto colour = parseColour(c["colour"].get<std::string>());
            if (!colour)
                fail<FormatError>(where, "channel '{}': colour {} is not \"#rrggbb\"", sc.name,
                                  utf8Prefix(c["colour"].dump(), 80));
            sc.colour = *colour;
            m.channels.push_back(std::move(sc));
        }
    }
    if (m.formatVersion == kFormatVersionSingle && m.channels.size() != 1)
        fail<FormatError>(where, "format_version 1 stores hold one channel, this lists {}",
                          m.channels.size());
}

// "interpretation" and "colour_transform", each checked against the channels and sample type.
void parseInterpretation(Manifest& m, const json& j, const fs::path& where) {
    const size_t nch = m.channels.size();
    m.interpretation = nch == 1 ? io::Interpretation::Grey : io::Interpretation::Multichannel;
    if (j.contains("interpretation")) {
        const json& in = j["interpretation"];
        const auto parsed =
            in.is_string() ? io::parseInterpretation(in.get<std::string>()) : std::nullopt;
        if (!parsed)
            fail<FormatError>(where, "'interpretation' {} is not grey, rgb, rgba or multichannel",
                              utf8Prefix(in.dump(), 80));
        m.interpretation = *parsed;
    }
    if (const int need = requiredChannels(m.interpretation); need > 0 && size_t(need) != nch)
        fail<FormatError>(where, "interpretation {} needs {} channels, the store has {}",
                          io::toString(m.interpretation), need, nch);
    if (j.contains("colour_transform")) {
        const json& ct = j["colour_transform"];
        if (ct != "rct" && ct != "none")
            fail<FormatError>(where, "'colour_transform' {} is not rct or none",
                              utf8Prefix(ct.dump(), 80));
        m.rct = ct == "rct";
    }
    if (m.rct &&
        (m.sampleType != SampleType::UInt8 || (m.interpretation != io::Interpretation::Rgb &&
                                               m.interpretation != io::Interpretation::Rgba)))
        fail<FormatError>(where,
                          "colour_transform rct is for uint8 rgb or rgba stores, this one is "
                          "{} {}",
                          sampleTypeName(m.sampleType), io::toString(m.interpretation));
}

// One record of "bricks" (files layout).
BrickRecord parseBrickRecord(const Manifest& m, const json& jb, const fs::path& where) {
    if (!jb.is_object()) fail<FormatError>(where, "a brick record is not an object");
    BrickRecord b;
    if (!jb.at("path").is_string()) fail<FormatError>(where, "a brick path is not a string");
    b.path = jb.at("path").get<std::string>();
    const auto idx = octantIndex(b.path, m.depth);
    if (!idx) fail<FormatError>(where, "bad brick path '{}' for depth {}", b.path, m.depth);
    b.index = *idx;
    b.box = m.brickBox(b.index);
    const uint32_t maxv = sampleMax(m.sampleType);
    b.minValue = uint32_t(intFrom(jb, "min", 0, maxv, where));
    b.maxValue = uint32_t(intFrom(jb, "max", b.minValue, maxv, where));
    const size_t nch = m.channels.size();
    if (nch > 1) {
        const json &cmin = jb.at("channel_min"), &cmax = jb.at("channel_max");
        if (!cmin.is_array() || !cmax.is_array() || cmin.size() != nch || cmax.size() != nch)
            fail<FormatError>(where, "brick '{}': channel_min and channel_max must list {} values",
                              b.path, nch);
        for (size_t c = 0; c < nch; ++c) {
            const int64_t mn = intValue(cmin[c], "channel_min", where);
            const int64_t mx = intValue(cmax[c], "channel_max", where);
            if (mn < 0 || mn > mx || mx > int64_t(maxv))
                fail<FormatError>(where, "brick '{}': channel {} range {}..{} is not in 0..{}",
                                  b.path, c, mn, mx, maxv);
            b.channelMin.push_back(uint32_t(mn));
            b.channelMax.push_back(uint32_t(mx));
        }
    }
    const json& pb = jb.at("prefix_bytes");
    if (!pb.is_array() || pb.size() != size_t(m.levels + 1) || b.box.empty())
        fail<FormatError>(where, "brick '{}' has a bad record", b.path);
    for (size_t k = 0; k < pb.size(); ++k) {
        const int64_t v = intValue(pb[k], "prefix_bytes", where);
        if (v < 0)
            fail<FormatError>(where, "brick '{}': prefix_bytes[{}] = {} is negative", b.path, k, v);
        b.prefixBytes.push_back(uint64_t(v));
    }
    const std::string problem = m.recordProblem(b);
    if (!problem.empty()) fail<FormatError>(where, "brick '{}': {}", b.path, problem);
    return b;
}

// "bricks": the files layout's list, each path once.
void parseBrickList(Manifest& m, const json& j, const fs::path& where) {
    const json& bricks = j.at("bricks");
    if (!bricks.is_array()) fail<FormatError>(where, "'bricks' must be an array");
    std::unordered_set<std::string> seen;
    for (const auto& jb : bricks) {
        BrickRecord b = parseBrickRecord(m, jb, where);
        if (!seen.insert(b.path).second)
            fail<FormatError>(where, "brick '{}' is listed twice", b.path);
        m.bricks.push_back(std::move(b));
    }
}

// "layout" of a sharded store: its totals, bounded by what its grid can hold.
void parseShardLayout(Manifest& m, const json& l, const fs::path& where) {
    if (m.formatVersion < kFormatVersionShards)
        fail<FormatError>(where, "a sharded layout needs format_version {}, this store is {}",
                          kFormatVersionShards, m.formatVersion);
    if (!l.is_object() || l.value("kind", "") != "shards")
        fail<FormatError>(where, "'layout' must be {{\"kind\": \"shards\", ...}}");
    ShardLayout& s = m.sharded;
    s.shardDepth = int(intFrom(l, "shard_depth", 0, m.depth, where));
    const int64_t shardGrid = m.shardGrid();
    s.shards = uint64_t(intFrom(l, "shards", 0, shardGrid * shardGrid * shardGrid, where));
    s.bricks = uint64_t(intFrom(l, "bricks", int64_t(s.shards), m.bricksTotal(), where));
    const uint32_t maxv = sampleMax(m.sampleType);
    s.minValue = uint32_t(intFrom(l, "min", 0, maxv, where));
    s.maxValue = uint32_t(intFrom(l, "max", s.minValue, maxv, where));
    const json& lb = l.at("level_bytes");
    if (!lb.is_array() || lb.size() != size_t(m.levels + 1))
        fail<FormatError>(where, "'level_bytes' must list {} sizes", m.levels + 1);
    const auto most = mulChecked(int64_t(s.bricks), int64_t(m.maxBrickFileBytes()));
    for (size_t k = 0; k < lb.size(); ++k) {
        const int64_t v = intValue(lb[k], "level_bytes", where);
        const int64_t hi = k == 0 ? most.value_or(INT64_MAX) : int64_t(s.levelBytes.back());
        if (v < 0 || v > hi)
            fail<FormatError>(where,
                              "'level_bytes'[{}] = {} is not in 0..{} (sizes shrink toward the "
                              "coarsest level)",
                              k, v, hi);
        s.levelBytes.push_back(uint64_t(v));
    }
    m.layout = BrickLayout::Shards;
}

}  // namespace

std::string Manifest::recordProblem(const BrickRecord& b) const {
    const size_t nch = channels.size();
    const uint32_t maxv = sampleMax(sampleType);
    if (b.minValue > b.maxValue || b.maxValue > maxv)
        return fmt::format("range {}..{} is not in 0..{}", b.minValue, b.maxValue, maxv);
    if (nch > 1) {
        if (b.channelMin.size() != nch || b.channelMax.size() != nch)
            return fmt::format("channel ranges must list {} values", nch);
        uint32_t lo = UINT32_MAX, hi = 0;
        for (size_t c = 0; c < nch; ++c) {
            if (b.channelMin[c] > b.channelMax[c] || b.channelMax[c] > maxv)
                return fmt::format("channel {} range {}..{} is not in 0..{}", c, b.channelMin[c],
                                   b.channelMax[c], maxv);
            lo = std::min(lo, b.channelMin[c]);
            hi = std::max(hi, b.channelMax[c]);
        }
        if (lo != b.minValue || hi != b.maxValue)
            return fmt::format("min/max {}..{} disagree with the channel ranges {}..{}", b.minValue,
                               b.maxValue, lo, hi);
    }
    if (b.prefixBytes.size() != size_t(levels + 1))
        return fmt::format("{} prefix sizes, the store has {} levels", b.prefixBytes.size(),
                           levels + 1);
    // Level k reads a prefix of the file: sizes shrink toward the coarsest level, which still
    // holds the header; the whole file is bounded by the brick's size.
    const uint64_t headerBytes = BrickHeader::headerBytes(levels, int(nch));
    for (size_t k = 0; k < b.prefixBytes.size(); ++k) {
        const uint64_t v = b.prefixBytes[k];
        const uint64_t hi = k == 0 ? maxBrickFileBytes() : b.prefixBytes[k - 1];
        if (v < headerBytes || v > hi)
            return fmt::format(
                "prefix_bytes[{}] = {} is not in {}..{} (prefix sizes shrink toward the "
                "coarsest level)",
                k, v, headerBytes, hi);
    }
    return {};
}

uint64_t Manifest::maxUpperBrickBytes(const Box3i& box) const {
    // Its samples coded, 8 bytes a coefficient at most, plus zstd's and the header's overhead.
    const uint64_t nch = channels.size();
    return uint64_t(box.volume()) * 8 * nch + 65536 * nch;
}

uint64_t Manifest::maxBrickFileBytes() const {
    // A brick file is at most its coefficients (4 bytes each at most) plus zstd's and the
    // header's overhead; anything larger is not a size this store can have.
    const uint64_t nch = channels.size();
    const auto coefficients = mulChecked(brickSize.product(), 8 * int64_t(nch));
    return coefficients ? uint64_t(*coefficients) + 65536 * nch : UINT64_MAX;
}

Manifest Manifest::fromJson(const json& j, const fs::path& where) {
    Manifest m;
    try {
        parseGeometry(m, j, where);
        parseChannels(m, j, where);
        parseInterpretation(m, j, where);
        checkedBytes(where, m.brickSize.product(), 8 * int64_t(m.channels.size()));
        if (j.contains("layout")) {
            if (j.contains("bricks"))
                fail<FormatError>(where, "a sharded store lists no 'bricks' in its manifest");
            parseShardLayout(m, j["layout"], where);
        } else {
            parseBrickList(m, j, where);
        }
        if (j.contains("upper_levels")) parseUpperLevels(m, j["upper_levels"], where);
    } catch (const json::exception& e) {
        fail<FormatError>(where, "malformed manifest: {}", e.what());
    }
    return m;
}

std::shared_ptr<const Directory> openStoreDir(const fs::path& storeDir) {
    std::error_code ec;
    if (!fs::is_directory(storeDir, ec)) fail<IoError>(storeDir, "no such store (not a folder)");
    return std::make_shared<const Directory>(storeDir);
}

Manifest Manifest::load(const fs::path& storeDir) {
    return load(*openStoreDir(storeDir));
}

Manifest Manifest::load(const Directory& dir) {
    const fs::path file = dir.path() / kManifestName;
    struct stat st {};
    if (::fstatat(dir.fd(), kManifestName, &st, AT_SYMLINK_NOFOLLOW) != 0 && errno == ENOENT)
        fail<FormatError>(dir.path(),
                          "not a complete store: {} is missing (an interrupted convert?)",
                          kManifestName);
    const InputFile in(dir, kManifestName);  // regular files only: a FIFO is refused
    return fromJson(readJsonFile(in, kJsonManifest), file);
}

void Manifest::checkFirstBrick(const Directory& dir) const {
    // The manifest's brick size and levels decide what readers allocate: one real brick file must
    // agree before anything is allocated for them. Its size, header and prefix sizes are compared
    // here; every other brick is compared the same way when it is read.
    if (bricks.empty()) return;
    const BrickRecord& b = bricks.front();
    checkBrick(dir, b, brickFileName(b.path), b.fileBytes());
}

void Manifest::checkBrick(const Directory& dir, const BrickRecord& b, const fs::path& relative,
                          uint64_t fileBytes) const {
    const InputFile in(dir, relative);
    const fs::path& file = in.path();
    if (in.size() != fileBytes)
        fail<FormatError>(file, "{} file is {} bytes, the {} says {} (truncated or replaced?)",
                          layout == BrickLayout::Shards ? "shard" : "brick", in.size(),
                          layout == BrickLayout::Shards ? "shard table" : "manifest", fileBytes);
    // The brick's own header, whatever its levels and channels (the largest header a brick can
    // have, or the brick): a header unlike the manifest's is named as such, not as truncated.
    std::vector<std::byte> head(
        size_t(std::min<uint64_t>(b.fileBytes(), BrickHeader::headerBytes(12, kMaxChannels))));
    in.readAt(b.offset, head);
    const BrickHeader h = parseBrickHeader(head, file);
    const std::string differs = headerDisagreement(h, b);
    if (!differs.empty())
        fail<FormatError>(file, "brick header disagrees with the manifest: {}", differs);
}

std::string Manifest::headerDisagreement(const BrickHeader& h, const BrickRecord& b,
                                         int level) const {
    std::string out;
    auto add = [&](const std::string& what) { out += (out.empty() ? "" : "; ") + what; };
    if (h.dims != brickSize)
        add(fmt::format("brick dims {}, the manifest's brick_size {}", toString(h.dims),
                        toString(brickSize)));
    if (h.levels != levels) add(fmt::format("{} levels, the manifest says {}", h.levels, levels));
    if (h.sampleBytes != int(sampleBytes(sampleType)))
        add(fmt::format("{}-byte samples, the manifest says {} ({} bytes)", h.sampleBytes,
                        sampleTypeName(sampleType), sampleBytes(sampleType)));
    if (h.channels != channelCount())
        add(fmt::format("{} channels, the manifest says {}", h.channels, channelCount()));
    if (h.rct != rct)
        add(fmt::format("colour transform {}, the manifest says {}", h.rct ? "on" : "off",
                        rct ? "on" : "off"));
    if (!out.empty()) return out;  // the prefix sizes of another layout say nothing more
    for (int k = level < 0 ? 0 : level; k <= (level < 0 ? levels : level); ++k)
        if (h.prefixBytes(k) != b.prefixBytes[size_t(k)])
            add(fmt::format("level {} prefix of {} bytes, the manifest says {}", k,
                            h.prefixBytes(k), b.prefixBytes[size_t(k)]));
    return out;
}

void Manifest::saveAtomic(const fs::path& storeDir) const {
    writeFileAtomic(storeDir / kManifestName, toJson().dump(1) + "\n");
}

fs::path brickFileName(const std::string& octant) {
    return fs::path("bricks") / (octant + ".vxb");
}

fs::path brickFilePath(const fs::path& storeDir, const std::string& octant) {
    return storeDir / brickFileName(octant);
}

int defaultDepth(Vec3i dims) {
    // Bricks of at most 64^3 voxels (256 KiB at 8 bits): fine enough that clipping against a tile
    // keeps little outside its frustum, large enough for one sequential read and good compression.
    // Counting voxels rather than the longest edge keeps elongated volumes (a 1k x 1k x 3k stack)
    // from being cut into tens of thousands of needle-thin bricks.
    constexpr int64_t kMaxBrickVoxels = 64 * 64 * 64;
    int depth = 0;
    while (depth < 6) {
        const int64_t g = int64_t{1} << depth;
        if (ceilDiv(dims.x, g) * ceilDiv(dims.y, g) * ceilDiv(dims.z, g) <= kMaxBrickVoxels) break;
        ++depth;
    }
    return depth;
}

Vec3i brickSizeFor(Vec3i dims, int depth, int levels) {
    const int64_t g = int64_t{1} << depth, m = int64_t{1} << levels;
    auto edge = [&](int64_t d) { return ceilDiv(ceilDiv(d, g), m) * m; };
    return {edge(dims.x), edge(dims.y), edge(dims.z)};
}

}  // namespace voxwall::store
