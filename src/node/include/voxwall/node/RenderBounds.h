// voxwall/node/RenderBounds.h — what a render will need, checked before the work starts: the
// memory a frame's tile images take (tile pixels x tiles, at the chosen scale) and the disk a
// camera path's frames take. Each check is a one-line error naming the flag or the folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "voxwall/wall/Wall.h"

namespace voxwall::node {

/// Memory a frame of `tiles` (col, row; all tiles when empty) of `wall` at `scale` needs
/// in the process that renders and collects it: every tile's 8-bit image twice (the node's copy
/// and the front-end's), and float framebuffers for the tile being drawn.
struct FrameMemory {
    uint64_t tiles = 0;
    int64_t tileWidth = 0, tileHeight = 0;  ///< pixels, after the scale
    uint64_t bytes = 0;
};
FrameMemory frameMemory(const wall::Wall& wall, double scale,
                        const std::vector<std::pair<int, int>>& tiles);

/// Bytes this process may still allocate: the smaller of the physical memory and what
/// `ulimit -v` / `ulimit -d` leave above what it already maps; `limitedBy` names which.
uint64_t usableMemory(std::string* limitedBy = nullptr);

/// ValueError naming --scale (or --tiles) when frameMemory is more than `usable` bytes.
void checkFrameMemory(const wall::Wall& wall, double scale,
                      const std::vector<std::pair<int, int>>& tiles, uint64_t usable,
                      const std::string& limitedBy);

/// Bytes free for this user on the file system holding `dir`.
uint64_t freeDiskBytes(const std::filesystem::path& dir);

/// IoError naming `dir` when `frames` more frames of `bytesPerFrame` each (measured on the
/// first one) would not fit in `freeBytes`.
void checkFramesFitDisk(const std::filesystem::path& dir, int64_t frames, uint64_t bytesPerFrame,
                        uint64_t freeBytes);

}  // namespace voxwall::node
