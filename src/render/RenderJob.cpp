// RenderJob.cpp — plan, render, write images and stats.
#include "voxwall/render/RenderJob.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/render/WallMosaic.h"

namespace voxwall::render {

namespace {

nlohmann::json vec(Vec3i v) {
    return {v.x, v.y, v.z};
}
double round3(double v) {
    return std::round(v * 1000.0) / 1000.0;
}

}  // namespace

RenderJob::Summary RenderJob::run() const {
    const Stopwatch total;
    const store::VolumeStore store(storeDir);
    const auto& m = store.manifest();
    for (const auto& [c, r] : options.tiles)
        if (!wall.findTile(c, r))
            throw ValueError(fmt::format("--tiles: ({},{}) is not a tile of the {} wall ({} x {})",
                                         c, r, wall.name, wall.columns, wall.rows));
    std::error_code ec;
    std::filesystem::create_directories(outDir, ec);
    if (ec || !std::filesystem::is_directory(outDir))
        fail<IoError>(outDir, "cannot create the output folder");

    const auto backend = makeTileBackend(renderer, volumeInfo(m), platform);
    Summary s;
    s.renderer = std::string(rendererName(backend->kind()));
    s.gl = backend->description();
    const Stopwatch planning;
    const view::WallPlan wallPlan = view::planWall(m, wall, view, plan);
    const double clipMs = planning.ms() / double(std::max<size_t>(wallPlan.tiles.size(), 1));

    WallRenderer wallRenderer(store, *backend, tf);
    WallMosaic mosaic(wall, options.scale);
    nlohmann::json tiles = nlohmann::json::array();
    double renderSum = 0;
    wallRenderer.render(
        wallPlan, options,
        [&](TileResult& r) {
            const Image img = r.image.toImage(options.params.background);
            if (writeTiles) writePng(outDir / fmt::format("tile_{}_{}.png", r.col, r.row), img);
            mosaic.place(r.col, r.row, img, r.level);
            nlohmann::json t;
            t["col"] = r.col;
            t["row"] = r.row;
            t["level"] = r.level ? nlohmann::json(*r.level) : nlohmann::json(nullptr);
            t["box"] = r.box ? nlohmann::json{{"lo", vec(r.box->lo)}, {"hi", vec(r.box->hi)}}
                             : nlohmann::json(nullptr);
            t["voxels"] = r.voxels;
            t["width"] = img.width;
            t["height"] = img.height;
            t["fallback"] = r.fallback;
            t["clip_ms"] = round3(r.clipMs);
            t["load_ms"] = round3(r.loadMs);
            t["upload_ms"] = round3(r.uploadMs);
            t["render_ms"] = round3(r.renderMs);
            t["read_ms"] = round3(r.readMs);
            t["warnings"] = r.warnings;
            tiles.push_back(std::move(t));
            ++s.tilesRendered;
            if (r.level) {
                ++s.tilesWithData;
                renderSum += r.renderMs;
            }
            spdlog::debug(
                "tile ({},{}): level {}, load {:.1f} ms, upload {:.1f} ms, render {:.1f} ms", r.col,
                r.row, r.level ? fmt::format("{}", *r.level) : "-", r.loadMs, r.uploadMs,
                r.renderMs);
        },
        clipMs);

    s.wallPng = outDir / "wall.png";
    s.levelsPng = outDir / "levels.png";
    s.statsJson = outDir / "stats.json";
    writePng(s.wallPng, mosaic.wallImage());
    writePng(s.levelsPng, mosaic.levelsImage(m.levels));
    s.meanRenderMs = s.tilesWithData ? renderSum / s.tilesWithData : 0;
    s.totalMs = total.ms();

    auto& j = s.stats;
    j["store"] = storeDir.string();
    j["dims"] = vec(m.dims);
    j["levels"] = m.levels;
    j["wall"] = wall.name;
    j["view"] = view.toJson();
    j["budget"] = wallPlan.budget;
    j["lod"] = wallPlan.lod;
    j["method"] = std::string(methodName(options.params.method));
    j["mode"] = std::string(modeName(options.params.mode));
    j["tf"] = tf.name();
    j["window"] = backend->window();
    j["scale"] = options.scale;
    j["renderer"] = s.renderer;
    j["gl"] = s.gl;
    j["tiles"] = std::move(tiles);
    j["tiles_rendered"] = s.tilesRendered;
    j["tiles_with_data"] = s.tilesWithData;
    j["mean_render_ms"] = round3(s.meanRenderMs);
    j["total_ms"] = round3(s.totalMs);
    writeFileAtomic(s.statsJson, j.dump(2) + "\n");
    const auto w = backend->window();
    writeFileAtomic(outDir / "tf.json", tf.toParaView(w[0], w[1]).dump(1) + "\n");
    return s;
}

}  // namespace voxwall::render
