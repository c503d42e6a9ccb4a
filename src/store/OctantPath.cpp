#include "voxwall/store/OctantPath.h"

namespace voxwall::store {

std::string octantPath(Vec3i idx, int depth) {
    if (depth == 0) return "r";
    std::string s(size_t(depth), '0');
    for (int t = 0; t < depth; ++t) {
        const int bit = depth - 1 - t;  // root first: the most significant bit of the index
        const int digit = int((idx.x >> bit) & 1) | int(((idx.y >> bit) & 1) << 1) |
                          int(((idx.z >> bit) & 1) << 2);
        s[size_t(t)] = char('0' + digit);
    }
    return s;
}

std::optional<Vec3i> octantIndex(std::string_view path, int depth) {
    if (depth == 0) return path == "r" ? std::optional<Vec3i>(Vec3i{}) : std::nullopt;
    if (path.size() != size_t(depth)) return std::nullopt;
    Vec3i idx;
    for (int t = 0; t < depth; ++t) {
        const char c = path[size_t(t)];
        if (c < '0' || c > '7') return std::nullopt;
        const int d = c - '0';
        idx.x = (idx.x << 1) | (d & 1);
        idx.y = (idx.y << 1) | ((d >> 1) & 1);
        idx.z = (idx.z << 1) | ((d >> 2) & 1);
    }
    return idx;
}

}  // namespace voxwall::store
