// voxwall/node/TileBackends.h — the TileBackend a node draws with (`--renderer cpu|gl|auto`).
//
// auto: GL on a hardware GL device; the CPU where the only GL is a software rasterizer (the
// renderer or EGL vendor names llvmpipe, softpipe or swrast) or where no GL context can be made.
#pragma once

#include <memory>

#include "voxwall/render/GlContext.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TileBackend.h"

namespace voxwall::node {

/// The backend for `renderer` on this node. volume: dims, spacing, sample type, value range of
/// what it will draw. Gl: RuntimeError naming each EGL platform tried when there is no context.
/// windows: the node shows its tiles in windows of its own (sharing GlfwWindows): a GL context
/// is then a hidden sharing GlfwWindow, so that they draw its pictures without a readback (a
/// headless EGL context, with a warning, where no window can be made).
std::unique_ptr<render::TileBackend> makeTileBackend(
    render::Renderer renderer, const render::VolumeInfo& volume,
    render::GlPlatform platform = render::GlPlatform::Auto, bool windows = false);

}  // namespace voxwall::node
