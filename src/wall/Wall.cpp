// Wall: geometry, validation and the JSON wall format (docs/WALLS.md).
#include "voxwall/wall/Wall.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"

namespace voxwall::wall {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kMaxGrid = 1000;
constexpr int kMaxPixels = 65536;
// Tiles may touch; only an overlap deeper than this (metres) is an error.
constexpr double kOverlapTolerance = 1e-9;

/// Reads one JSON object, naming keys by their dotted path and rejecting unknown ones (typos).
class ObjectReader {
  public:
    ObjectReader(const json& j, std::string context, const fs::path& where)
        : mJson(j), mContext(std::move(context)), mWhere(where) {
        if (!j.is_object()) fail<FormatError>(mWhere, "{} must be an object", name());
    }

    bool has(const char* key) const { return mJson.contains(key); }

    const json& at(const char* key) {
        mSeen.insert(key);
        if (!mJson.contains(key)) fail<FormatError>(mWhere, "{} is missing", keyName(key));
        return mJson.at(key);
    }

    int integer(const char* key, int lo, int hi) {
        const json& v = at(key);
        if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
            fail<FormatError>(mWhere, "{} must be an integer in [{}, {}] (got {})", keyName(key),
                              lo, hi, v.dump());
        return v.get<int>();
    }
    int integer(const char* key, int lo, int hi, int fallback) {
        return has(key) ? integer(key, lo, hi) : (mSeen.insert(key), fallback);
    }

    /// A finite number > 0 (positive) or >= 0.
    double length(const char* key, bool positive) {
        const json& v = at(key);
        if (!v.is_number() || !std::isfinite(v.get<double>()) ||
            (positive ? v.get<double>() <= 0 : v.get<double>() < 0))
            fail<FormatError>(mWhere, "{} must be a {} length in metres (got {})", keyName(key),
                              positive ? "positive" : "non-negative", v.dump());
        return v.get<double>();
    }

    std::string string(const char* key, bool allowEmpty) {
        const json& v = at(key);
        if (!v.is_string() || (!allowEmpty && v.get<std::string>().empty()))
            fail<FormatError>(mWhere, "{} must be a{} string", keyName(key),
                              allowEmpty ? "" : " non-empty");
        return v.get<std::string>();
    }

    /// Call after reading: any key not read is a typo or an unsupported option.
    void finish() const {
        for (auto it = mJson.begin(); it != mJson.end(); ++it)
            if (!mSeen.count(it.key()))
                fail<FormatError>(mWhere, "unknown key {}", keyName(it.key().c_str()));
    }

    std::string keyName(const char* key) const {
        return mContext.empty() ? fmt::format("'{}'", key) : fmt::format("'{}.{}'", mContext, key);
    }
    std::string name() const {
        return mContext.empty() ? std::string("the wall") : "'" + mContext + "'";
    }
    const std::string& context() const { return mContext; }

  private:
    const json& mJson;
    std::string mContext;
    const fs::path& mWhere;
    std::set<std::string> mSeen;
};

std::string defaultHost(int node) {
    return fmt::format("node{:02}", node);
}

}  // namespace

const Tile* Wall::findTile(int col, int row) const {
    for (const auto& t : tiles)
        if (t.col == col && t.row == row) return &t;
    return nullptr;
}

const Tile& Wall::tile(int col, int row) const {
    if (const Tile* t = findTile(col, row)) return *t;
    throw ValueError(
        fmt::format("wall '{}' has no tile ({},{}) (layout {}x{})", name, col, row, columns, rows));
}

std::vector<size_t> Wall::tilesOfNode(int node) const {
    std::vector<size_t> out;
    for (size_t i = 0; i < tiles.size(); ++i)
        if (tiles[i].node == node) out.push_back(i);
    std::sort(out.begin(), out.end(),
              [&](size_t a, size_t b) { return tiles[a].display < tiles[b].display; });
    return out;
}

Rect Wall::tileRect(const Tile& t) const {
    if (t.position) return {(*t.position)[0], (*t.position)[1], tileWidthM, tileHeightM};
    return {t.col * (tileWidthM + bezel.left + bezel.right),
            t.row * (tileHeightM + bezel.top + bezel.bottom), tileWidthM, tileHeightM};
}

Rect Wall::canvas() const {
    if (tiles.empty()) return {0, 0, 0, 0};
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (const auto& t : tiles) {
        const Rect r = tileRect(t);
        x0 = std::min(x0, r.x), y0 = std::min(y0, r.y);
        x1 = std::max(x1, r.right()), y1 = std::max(y1, r.bottom());
    }
    return {x0, y0, x1 - x0, y1 - y0};
}

Rect Wall::tileRectPx(const Tile& t) const {
    const Rect c = canvas(), r = tileRect(t);
    return {(r.x - c.x) / pitchX(), (r.y - c.y) / pitchY(), double(tileWidthPx),
            double(tileHeightPx)};
}

std::array<double, 2> Wall::canvasPx() const {
    const Rect c = canvas();
    return {c.width / pitchX(), c.height / pitchY()};
}

double Wall::defaultViewingDistance() const {
    if (viewingDistance) return *viewingDistance;
    const Rect c = canvas();
    return std::max(c.width, c.height);
}

void Wall::validate(const fs::path& where) const {
    if (columns < 1 || rows < 1 || columns > kMaxGrid || rows > kMaxGrid)
        fail<FormatError>(where, "layout {}x{} is out of range (1..{} per axis)", columns, rows,
                          kMaxGrid);
    if (tileWidthPx < 1 || tileHeightPx < 1 || tileWidthPx > kMaxPixels ||
        tileHeightPx > kMaxPixels)
        fail<FormatError>(where, "tile resolution {}x{} is out of range (1..{})", tileWidthPx,
                          tileHeightPx, kMaxPixels);
    if (!(tileWidthM > 0) || !(tileHeightM > 0) || !std::isfinite(tileWidthM) ||
        !std::isfinite(tileHeightM))
        fail<FormatError>(where, "tile size {} x {} m must be positive", tileWidthM, tileHeightM);
    for (double b : {bezel.left, bezel.right, bezel.top, bezel.bottom})
        if (!(b >= 0) || !std::isfinite(b))
            fail<FormatError>(where, "bezels must be non-negative lengths");
    if (viewingDistance && !(*viewingDistance > 0))
        fail<FormatError>(where, "viewing distance must be positive");
    if (nodes.empty()) fail<FormatError>(where, "the wall has no nodes");

    std::map<std::pair<int, int>, const Tile*> cells;
    std::map<std::pair<int, int>, int> displays;  // (node, display) -> count
    std::vector<int> tilesPerNode(nodes.size(), 0);
    for (const auto& t : tiles) {
        if (t.col < 0 || t.col >= columns || t.row < 0 || t.row >= rows)
            fail<FormatError>(where, "tile ({},{}) is outside the {}x{} layout", t.col, t.row,
                              columns, rows);
        if (t.node < 0 || size_t(t.node) >= nodes.size())
            fail<FormatError>(where, "tile ({},{}) is on node {}, which does not exist", t.col,
                              t.row, t.node);
        if (auto [it, fresh] = cells.emplace(std::pair{t.col, t.row}, &t); !fresh)
            fail<FormatError>(where, "tile ({},{}) is on two nodes: '{}' and '{}'", t.col, t.row,
                              nodes[size_t(it->second->node)].host, nodes[size_t(t.node)].host);
        if (t.display < 0)
            fail<FormatError>(where, "tile ({},{}) has a negative display index", t.col, t.row);
        if (++displays[{t.node, t.display}] > 1)
            fail<FormatError>(where, "node '{}' drives display {} twice",
                              nodes[size_t(t.node)].host, t.display);
        if (t.position && (!std::isfinite((*t.position)[0]) || !std::isfinite((*t.position)[1])))
            fail<FormatError>(where, "tile ({},{}) has a non-finite position", t.col, t.row);
        ++tilesPerNode[size_t(t.node)];
    }
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < columns; ++c)
            if (!cells.count({c, r})) fail<FormatError>(where, "tile ({},{}) is on no node", c, r);
    for (size_t n = 0; n < nodes.size(); ++n) {
        if (nodes[n].host.empty()) fail<FormatError>(where, "node {} has no host name", n);
        if (tilesPerNode[n] == 0)
            fail<FormatError>(where, "node '{}' drives no tile", nodes[n].host);
    }
    // Overlaps: only explicit positions can make tiles overlap, but check all pairs anyway
    // (n^2 over at most a few thousand tiles).
    for (size_t i = 0; i < tiles.size(); ++i) {
        const Rect a = tileRect(tiles[i]);
        for (size_t k = i + 1; k < tiles.size(); ++k) {
            const Rect b = tileRect(tiles[k]);
            const double ox = std::min(a.right(), b.right()) - std::max(a.x, b.x);
            const double oy = std::min(a.bottom(), b.bottom()) - std::max(a.y, b.y);
            if (ox > kOverlapTolerance && oy > kOverlapTolerance)
                fail<FormatError>(where, "tiles ({},{}) and ({},{}) overlap", tiles[i].col,
                                  tiles[i].row, tiles[k].col, tiles[k].row);
        }
    }
}

json Wall::toJson() const {
    json j;
    j["format"] = "voxwall-wall";
    j["name"] = name;
    if (!description.empty()) j["description"] = description;
    j["layout"] = {{"columns", columns}, {"rows", rows}};
    j["resolution"] = {{"width", tileWidthPx}, {"height", tileHeightPx}};
    json dims = {{"tile_width", tileWidthM},
                 {"tile_height", tileHeightM},
                 {"tile_borders",
                  {{"left", bezel.left},
                   {"right", bezel.right},
                   {"top", bezel.top},
                   {"bottom", bezel.bottom}}}};
    if (viewingDistance) dims["viewing_distance"] = *viewingDistance;
    j["dimensions"] = dims;
    json arr = json::array();
    for (size_t n = 0; n < nodes.size(); ++n) {
        json ts = json::array();
        for (size_t i : tilesOfNode(int(n))) {
            const Tile& t = tiles[i];
            json jt = {{"column", t.col}, {"row", t.row}, {"display", t.display}};
            if (t.position) jt["position"] = *t.position;
            ts.push_back(jt);
        }
        arr.push_back({{"host", nodes[n].host}, {"tiles", ts}});
    }
    j["nodes"] = arr;
    return j;
}

Wall Wall::fromJson(const json& j, const fs::path& where) {
    Wall w;
    ObjectReader top(j, "", where);
    if (top.has("format") && top.string("format", false) != "voxwall-wall")
        fail<FormatError>(where, "'format' must be \"voxwall-wall\"");
    w.name = top.has("name") ? top.string("name", false) : where.stem().string();
    if (top.has("description")) w.description = top.string("description", true);
    {
        ObjectReader layout(top.at("layout"), "layout", where);
        w.columns = layout.integer("columns", 1, kMaxGrid);
        w.rows = layout.integer("rows", 1, kMaxGrid);
        layout.finish();
    }
    {
        ObjectReader res(top.at("resolution"), "resolution", where);
        w.tileWidthPx = res.integer("width", 1, kMaxPixels);
        w.tileHeightPx = res.integer("height", 1, kMaxPixels);
        res.finish();
    }
    if (top.has("dimensions")) {
        ObjectReader dims(top.at("dimensions"), "dimensions", where);
        w.tileWidthM = dims.length("tile_width", true);
        w.tileHeightM = dims.length("tile_height", true);
        if (dims.has("tile_borders")) {
            ObjectReader b(dims.at("tile_borders"), "dimensions.tile_borders", where);
            w.bezel.left = b.has("left") ? b.length("left", false) : 0;
            w.bezel.right = b.has("right") ? b.length("right", false) : 0;
            w.bezel.top = b.has("top") ? b.length("top", false) : 0;
            w.bezel.bottom = b.has("bottom") ? b.length("bottom", false) : 0;
            b.finish();
        }
        if (dims.has("viewing_distance")) w.viewingDistance = dims.length("viewing_distance", true);
        dims.finish();
    } else {
        // No physical size given: square pixels of 0.25 mm (a typical desktop monitor), no bezels.
        w.tileWidthM = w.tileWidthPx * 0.00025;
        w.tileHeightM = w.tileHeightPx * 0.00025;
    }

    if (top.has("nodes")) {
        if (top.has("tiles_per_node"))
            fail<FormatError>(where, "give either 'nodes' or 'tiles_per_node', not both");
        const json& nodes = top.at("nodes");
        if (!nodes.is_array() || nodes.empty())
            fail<FormatError>(where, "'nodes' must be a non-empty array");
        for (size_t n = 0; n < nodes.size(); ++n) {
            const std::string ctx = fmt::format("nodes[{}]", n);
            ObjectReader node(nodes[n], ctx, where);
            w.nodes.push_back({node.string("host", false)});
            const json& ts = node.at("tiles");
            if (!ts.is_array()) fail<FormatError>(where, "'{}.tiles' must be an array", ctx);
            for (size_t i = 0; i < ts.size(); ++i) {
                ObjectReader jt(ts[i], fmt::format("{}.tiles[{}]", ctx, i), where);
                Tile t;
                t.col = jt.integer("column", -kMaxGrid, kMaxGrid);
                t.row = jt.integer("row", -kMaxGrid, kMaxGrid);
                t.display = jt.integer("display", 0, 1000, int(i));
                t.node = int(n);
                t.host = w.nodes.back().host;
                if (jt.has("position")) {
                    const json& p = jt.at("position");
                    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
                        fail<FormatError>(where, "'{}.tiles[{}].position' must be [x, y] in metres",
                                          ctx, i);
                    t.position = std::array<double, 2>{p[0].get<double>(), p[1].get<double>()};
                }
                jt.finish();
                w.tiles.push_back(t);
            }
            node.finish();
        }
    } else {
        // The paper's mapping: tiles in row-major order from the top-left, tiles_per_node
        // consecutive tiles per node (on a 10-column wall: pairs of horizontal neighbours).
        const int perNode = top.integer("tiles_per_node", 1, 1000, 2);
        const int count = w.columns * w.rows;
        for (int n = 0; n * perNode < count; ++n) w.nodes.push_back({defaultHost(n)});
        for (int i = 0; i < count; ++i) {
            Tile t;
            t.col = i % w.columns;
            t.row = i / w.columns;
            t.node = i / perNode;
            t.display = i % perNode;
            t.host = w.nodes[size_t(t.node)].host;
            w.tiles.push_back(t);
        }
    }
    top.finish();
    std::sort(w.tiles.begin(), w.tiles.end(), [](const Tile& a, const Tile& b) {
        return std::pair{a.row, a.col} < std::pair{b.row, b.col};
    });
    w.validate(where);
    return w;
}

Wall Wall::load(const fs::path& path) {
    return fromJson(readJsonFile(path, kJsonHandWritten), path);
}

Wall Wall::resolve(const std::string& presetOrFile) {
    const auto names = presetNames();
    if (std::find(names.begin(), names.end(), presetOrFile) != names.end())
        return preset(presetOrFile);
    std::error_code ec;
    if (fs::exists(presetOrFile, ec)) return load(presetOrFile);
    throw ValueError(fmt::format("`wall`: '{}' is neither a preset ({}) nor a file", presetOrFile,
                                 fmt::join(names, ", ")));
}

}  // namespace voxwall::wall
