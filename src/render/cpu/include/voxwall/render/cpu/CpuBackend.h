// voxwall/render/cpu/CpuBackend.h — the CPU TileBackend: level volumes kept in memory, tiles
// drawn by CpuRayCaster (SIMD, threaded over screen blocks) into float images.
#pragma once

#include <memory>

#include "voxwall/render/Sampling.h"
#include "voxwall/render/TileBackend.h"

namespace voxwall::render {

std::unique_ptr<TileBackend> makeCpuBackend(const VolumeInfo& volume);

}  // namespace voxwall::render
