// voxwall/store/OctantPath.h — naming octree leaves (bricks) by their octant path.
//
// An octree of depth D has a grid of 2^D bricks per axis. A leaf's name is its path from the
// root: D digits 0-7, root first; each digit says which child was taken at that tree level, with
// bit 0 = x (0 = low half), bit 1 = y, bit 2 = z (the paper's Fig. 1). Depth 0 (one brick, the
// whole volume) is named "r".
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "voxwall/core/Vec3.h"

namespace voxwall::store {

/// Path of the brick at grid index idx (each component in [0, 2^depth)).
std::string octantPath(Vec3i idx, int depth);
/// Grid index of a path; nullopt if the path is malformed for that depth.
std::optional<Vec3i> octantIndex(std::string_view path, int depth);

}  // namespace voxwall::store
