// voxwall/render/RenderJob.h — a whole `voxwall render`: plan the wall, render its tiles from
// the store, and write DIR/tile_<col>_<row>.png, DIR/wall.png, DIR/levels.png, DIR/stats.json.
// Shared by the render and demo commands.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/render/GlContext.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/WallRenderer.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::render {

struct RenderJob {
    std::filesystem::path storeDir;
    wall::Wall wall;
    view::ViewParams view;
    view::PlanOptions plan;
    TransferFunction tf;
    WallRenderOptions options;
    std::filesystem::path outDir;
    GlPlatform platform = GlPlatform::Auto;
    Renderer renderer = Renderer::Auto;  ///< per node (auto: GL on a hardware device)
    bool writeTiles = true;              ///< tile_<col>_<row>.png (the mosaics are always written)

    struct Summary {
        int tilesRendered = 0, tilesWithData = 0;
        double meanRenderMs = 0, totalMs = 0;
        std::string renderer;  ///< "cpu" or "gl": what drew the tiles
        std::string gl;        ///< the backend's description
        std::filesystem::path wallPng, levelsPng, statsJson;
        nlohmann::json stats;
    };
    /// IoError / FormatError for the store and the output folder, RuntimeError for GL.
    Summary run() const;
};

}  // namespace voxwall::render
