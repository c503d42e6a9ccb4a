// voxwall/render/gl/GlBackend.h — the GL TileBackend: level volumes as 3D textures, tiles
// drawn by VolumeRenderer (the slicer or the GL ray caster) into float framebuffers, pictures
// left in the GPU (read back only at the size asked).
#pragma once

#include <memory>

#include "voxwall/render/GlContext.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TileBackend.h"

namespace voxwall::render {

/// A GL backend drawing in `context` (an EglContext, or a hidden GlfwWindow whose objects the
/// node's tile windows share: sharedWithWindows, so they draw its pictures without a readback).
std::unique_ptr<TileBackend> makeGlBackend(std::unique_ptr<GlContext> context,
                                           bool sharedWithWindows, const VolumeInfo& volume);

}  // namespace voxwall::render
