// voxwall/wall/Wall.h — a tiled display wall: its grid of tiles, their pixels, physical size and
// bezels, and which cluster node (host, display) drives each tile.
//
// Conventions (docs/WALLS.md has the file format):
// - Tiles are named by (col, row) in a columns x rows layout; col 0 is the left column, row 0 the
//   TOP row.
// - Physical lengths are in metres (as in SAGE2 configs). Tile width/height are the active
//   (pixel) area; bezels are the inactive borders around it. The gap between two neighbouring
//   tiles (the mullion) is right bezel + left bezel horizontally, bottom + top vertically.
// - Wall coordinates ("wall metres"): origin at the top-left corner of the active area of tile
//   (0,0) of a regular layout, x right, y DOWN. A tile's rectangle is its active area. Without an
//   explicit position, tile (c,r) sits at (c*(w+left+right), r*(h+top+bottom)).
// - The canvas is the bounding rectangle of all tiles' active areas: the whole-wall image. Its
//   content behind bezels is not shown (bezel compensation), so lines stay straight across them.
// - Wall pixels: canvas metres divided by the pixel pitch (tile metres / tile pixels per axis),
//   origin at the canvas's top-left, y down. Pixel (i, j) of a tile covers [i, i+1) x [j, j+1)
//   of that tile's pixels, counted from its top-left.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace voxwall::wall {

/// An axis-aligned rectangle in wall metres (or wall pixels): top-left (x, y), y down.
struct Rect {
    double x = 0, y = 0, width = 0, height = 0;
    double right() const { return x + width; }
    double bottom() const { return y + height; }
};

/// Inactive borders around a tile's active area, in metres.
struct Bezel {
    double left = 0, right = 0, top = 0, bottom = 0;
};

struct Tile {
    int col = 0, row = 0;
    int node = 0;      ///< index into Wall::nodes
    std::string host;  ///< the node's host (copy of nodes[node].host)
    int display = 0;   ///< output index on that node (0, 1, ...)
    /// Explicit top-left of the active area in wall metres (irregular walls); else the grid's.
    std::optional<std::array<double, 2>> position;
};

struct Node {
    std::string host;
};

struct Wall {
    std::string name;
    std::string description;
    int columns = 1, rows = 1;
    int tileWidthPx = 1920, tileHeightPx = 1080;   ///< pixels per tile
    double tileWidthM = 0.48, tileHeightM = 0.27;  ///< active area per tile, metres
    Bezel bezel;
    /// Preferred distance of a viewer from the wall (metres); default eye for perspective.
    std::optional<double> viewingDistance;
    std::vector<Node> nodes;
    std::vector<Tile> tiles;  ///< sorted by (row, col); exactly one per layout cell

    size_t tileCount() const { return tiles.size(); }
    /// The tile at (col, row); nullptr if there is none.
    const Tile* findTile(int col, int row) const;
    /// The tile at (col, row); ValueError if there is none.
    const Tile& tile(int col, int row) const;
    /// Indices into tiles of the tiles driven by node n, in display order.
    std::vector<size_t> tilesOfNode(int node) const;

    /// Active area of a tile in wall metres.
    Rect tileRect(const Tile& t) const;
    /// Bounding rectangle of all active areas, wall metres.
    Rect canvas() const;
    double pitchX() const { return tileWidthM / tileWidthPx; }  ///< metres per pixel
    double pitchY() const { return tileHeightM / tileHeightPx; }
    /// A tile's rectangle in wall pixels (origin: canvas top-left).
    Rect tileRectPx(const Tile& t) const;
    /// Canvas size in pixels, bezels included (the whole-wall viewport).
    std::array<double, 2> canvasPx() const;
    /// Sum of the tiles' pixels, bezels excluded.
    int64_t pixelCount() const {
        return int64_t(tileWidthPx) * tileHeightPx * int64_t(tiles.size());
    }
    /// The viewer distance used when none is given: viewingDistance, else the canvas's larger side.
    double defaultViewingDistance() const;

    /// Checks sizes, the node mapping and overlaps; FormatError "where: problem" otherwise.
    void validate(const std::filesystem::path& where) const;

    /// Canonical JSON (always lists nodes and their tiles); fromJson(toJson()) gives the same wall.
    nlohmann::json toJson() const;
    /// Parses and validates; FormatError naming `where` and the offending key.
    static Wall fromJson(const nlohmann::json& j, const std::filesystem::path& where);
    /// Reads a wall file; IoError if unreadable, FormatError if invalid.
    static Wall load(const std::filesystem::path& path);
    /// A built-in wall ("hiperwall", "desktop"); ValueError for an unknown name.
    static Wall preset(const std::string& name);
    static std::vector<std::string> presetNames();
    /// A preset name, else a file path; ValueError if it is neither.
    static Wall resolve(const std::string& presetOrFile);
};

}  // namespace voxwall::wall
