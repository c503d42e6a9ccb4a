// TileBackends.cpp — the auto choice between the GL and the CPU backend (TileBackends.h).
#include "voxwall/node/TileBackends.h"

#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/display/GlfwWindow.h"
#include "voxwall/render/cpu/CpuBackend.h"
#include "voxwall/render/gl/EglContext.h"
#include "voxwall/render/gl/GlBackend.h"

namespace voxwall::node {

using render::GlContext;
using render::GlPlatform;
using render::Renderer;
using render::TileBackend;
using render::VolumeInfo;

std::unique_ptr<TileBackend> makeTileBackend(Renderer renderer, const VolumeInfo& volume,
                                             GlPlatform platform, bool windows) {
    if (renderer == Renderer::Cpu) return makeCpuBackend(volume);
    std::unique_ptr<GlContext> context;
    bool shared = false;
    if (windows) {
        // The node's tile windows share this hidden window's objects: they draw its pictures
        // straight from their textures.
        try {
            display::WindowPlacement hidden;
            hidden.visible = false;
            hidden.share = true;
            context =
                std::make_unique<display::GlfwWindow>(16, 16, "voxwall: node context", hidden);
            shared = true;
        } catch (const RuntimeError& e) {
            spdlog::warn(
                "no window context to share with the tile windows ({}); drawing "
                "headless and reading each picture back",
                e.what());
        }
    }
    try {
        if (!context) context = std::make_unique<render::EglContext>(platform);
    } catch (const RuntimeError& e) {
        if (renderer == Renderer::Gl) throw;
        spdlog::info("renderer auto: no GL context ({}); drawing on the CPU", e.what());
        return makeCpuBackend(volume);
    }
    if (renderer == Renderer::Auto && render::isSoftwareGl(context->description())) {
        spdlog::info("renderer auto: {} is a software rasterizer; drawing on the CPU",
                     context->description());
        context.reset();
        return makeCpuBackend(volume);
    }
    return makeGlBackend(std::move(context), shared, volume);
}

}  // namespace voxwall::node
