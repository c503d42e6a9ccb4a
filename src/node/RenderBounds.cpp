// RenderBounds.cpp — memory and disk estimates of a render, checked up front.
#include "voxwall/node/RenderBounds.h"

#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

namespace voxwall::node {

namespace {

// Per pixel of every tile: its 8-bit RGBA image in the node's frame and in the front-end's
// packet (both alive while the frame is recorded).
constexpr uint64_t kHeldBytesPerPixel = 2 * 4;
// Per pixel of the tile being drawn: the float RGBA framebuffer, its float readback and the
// renderer's scratch of the same size.
constexpr uint64_t kDrawBytesPerPixel = 3 * 16;

std::string gb(uint64_t bytes) {
    return fmt::format("{:.1f} GB", double(bytes) / 1e9);
}

/// Bytes this process maps now (/proc/self/statm's first field, in pages).
uint64_t mappedBytes() {
    std::ifstream statm("/proc/self/statm");
    uint64_t pages = 0;
    statm >> pages;
    return pages * uint64_t(::sysconf(_SC_PAGESIZE));
}

}  // namespace

FrameMemory frameMemory(const wall::Wall& wall, double scale,
                        const std::vector<std::pair<int, int>>& tiles) {
    FrameMemory m;
    m.tiles = tiles.empty() ? wall.tileCount() : tiles.size();
    // As NodeRenderer sizes a tile: lround(pixels * scale), at least 1.
    m.tileWidth = std::max<int64_t>(1, std::llround(wall.tileWidthPx * scale));
    m.tileHeight = std::max<int64_t>(1, std::llround(wall.tileHeightPx * scale));
    const uint64_t px = uint64_t(m.tileWidth) * uint64_t(m.tileHeight);
    m.bytes = m.tiles * px * kHeldBytesPerPixel + px * kDrawBytesPerPixel;
    return m;
}

uint64_t usableMemory(std::string* limitedBy) {
    uint64_t usable = uint64_t(::sysconf(_SC_PHYS_PAGES)) * uint64_t(::sysconf(_SC_PAGESIZE));
    std::string why = "the physical memory";
    const uint64_t mapped = mappedBytes();
    for (auto [resource, name] : {std::pair{RLIMIT_AS, "ulimit -v"}, {RLIMIT_DATA, "ulimit -d"}}) {
        rlimit r{};
        if (::getrlimit(resource, &r) != 0 || r.rlim_cur == RLIM_INFINITY) continue;
        const uint64_t left = r.rlim_cur > mapped ? uint64_t(r.rlim_cur) - mapped : 0;
        if (left < usable) {
            usable = left;
            why = fmt::format("what {} leaves", name);
        }
    }
    if (limitedBy) *limitedBy = why;
    return usable;
}

void checkFrameMemory(const wall::Wall& wall, double scale,
                      const std::vector<std::pair<int, int>>& tiles, uint64_t usable,
                      const std::string& limitedBy) {
    const FrameMemory m = frameMemory(wall, scale, tiles);
    if (m.bytes <= usable) return;
    throw ValueError(fmt::format(
        "`scale` {}: {} tile{} of {}x{} pixels ({:.2f} Gpx) of the {} wall need about {} to "
        "render and hold, more than the {} this process may use ({}); use a smaller `scale` or "
        "fewer `tiles`",
        scale, m.tiles, m.tiles == 1 ? "" : "s", m.tileWidth, m.tileHeight,
        double(m.tiles) * double(m.tileWidth) * double(m.tileHeight) / 1e9, wall.name, gb(m.bytes),
        gb(usable), limitedBy));
}

uint64_t freeDiskBytes(const std::filesystem::path& dir) {
    struct statvfs s {};
    if (::statvfs(dir.c_str(), &s) != 0)
        fail<IoError>(dir, "cannot query the free space: {}", std::strerror(errno));
    return uint64_t(s.f_bavail) * uint64_t(s.f_frsize);
}

void checkFramesFitDisk(const std::filesystem::path& dir, int64_t frames, uint64_t bytesPerFrame,
                        uint64_t freeBytes) {
    if (frames <= 0) return;
    // Keep a reserve: the frames are not the only files the disk holds.
    const double need = double(frames) * double(bytesPerFrame);
    const double room = double(freeBytes) * 0.9;
    if (need <= room) return;
    fail<IoError>(dir,
                  "the camera path's {} further frames need about {} at {:.0f} kB a frame (the "
                  "first one), more than the {} free here",
                  frames, gb(uint64_t(need)), double(bytesPerFrame) / 1e3, gb(freeBytes));
}

}  // namespace voxwall::node
