// ClusterMaster.cpp — frames, refinement steps, mosaics, stats.json.
#include "voxwall/node/ClusterMaster.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/node/RefinementClock.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/WallMosaic.h"
#include "voxwall/render/WallRenderer.h"

namespace voxwall::node {

namespace {

using Clock = std::chrono::steady_clock;
double round3(double v) {
    return std::round(v * 1000.0) / 1000.0;
}
nlohmann::json vec(Vec3i v) {
    return {v.x, v.y, v.z};
}

nlohmann::json tileJson(const TilePacket& p) {
    const auto& f = p.frame;
    nlohmann::json t;
    t["col"] = f.col;
    t["row"] = f.row;
    t["level"] = f.level ? nlohmann::json(*f.level) : nlohmann::json(nullptr);
    t["box"] = f.box ? nlohmann::json{{"lo", vec(f.box->lo)}, {"hi", vec(f.box->hi)}}
                     : nlohmann::json(nullptr);
    t["voxels"] = f.voxels;
    t["width"] = p.width;
    t["height"] = p.height;
    t["fallback"] = f.fallback;
    t["load_ms"] = round3(f.loadMs);
    t["upload_ms"] = round3(f.uploadMs);
    t["render_ms"] = round3(f.renderMs);
    t["warnings"] = f.warnings;
    t["rank"] = p.rank;
    t["host"] = p.host;
    return t;
}

}  // namespace

ClusterMaster::ClusterMaster(const RenderRequest& request, const store::Manifest& manifest,
                             FrameTransport& transport, int fallbackLevel, std::string gl,
                             std::string renderer)
    : mRequest(request),
      mManifest(manifest),
      mTransport(transport),
      mFallbackLevel(fallbackLevel),
      mGl(std::move(gl)),
      mRenderer(std::move(renderer)) {}

int ClusterMaster::run() {
    const auto& job = mRequest.job;
    const auto& co = mRequest.cluster;
    const auto tStart = Clock::now();
    auto nowMs = [&] {
        return std::chrono::duration<double, std::milli>(Clock::now() - tStart).count();
    };

    const bool scripted = !co.cameraPath.empty();
    const CameraPath path =
        scripted ? CameraPath::load(co.cameraPath, job.view) : CameraPath::single(job.view);
    const bool fallbackOnly = job.options.fallbackOnly;
    std::error_code ec;
    std::filesystem::create_directories(job.outDir, ec);
    if (ec || !std::filesystem::is_directory(job.outDir))
        fail<IoError>(job.outDir, "cannot create the output folder");
    const auto framesDir = job.outDir / "frames";
    if (scripted) {
        std::filesystem::create_directories(framesDir, ec);
        if (ec) fail<IoError>(framesDir, "cannot create the frames folder");
    }

    RefinementClock clock(mFallbackLevel, co.refineMs);
    clock.interact(nowMs());
    std::optional<view::ViewParams> lastView;  ///< the still view (none while interacting)
    nlohmann::json frames = nlohmann::json::array(), refinements = nlohmann::json::array();
    std::vector<TilePacket> lastTiles;
    std::optional<render::WallMosaic> lastMosaic;
    // stillFrameMs: the frames' own time since the view came to rest, without the front-end's
    // mosaics and PNG files (a wall shows frames, it does not write them).
    double frameMsSum = 0, stillStartMs = 0, stillFrameMs = 0;
    int64_t frameCount = 0, stillStartFrame = 0;
    bool refining = false;

    for (size_t si = 0; si < path.segments().size(); ++si) {
        const auto& seg = path.segments()[si];
        for (int i = 0; i < seg.frames; ++i) {
            FrameState st;
            st.frame = frameCount;
            st.view = seg.viewAt(i);
            st.interacting = seg.interacting || fallbackOnly;
            const double t0 = nowMs();
            if (st.interacting || st.view != lastView) {
                clock.interact(t0);
                refining = !st.interacting;
                stillStartMs = t0;
                stillFrameMs = 0;
                stillStartFrame = frameCount;
            }
            lastView = st.interacting ? std::nullopt : std::optional(st.view);
            if (!scripted && !st.interacting) {
                // One picture: straight to each tile's final level, as RenderJob draws it.
                st.waitForLoads = true;
                st.targetLevel = 0;
            } else {
                st.targetLevel = clock.target();
            }
            if (frameCount == 0) st.tf = job.tf;

            const NodeReport report = mTransport.runFrame(st);
            std::vector<TilePacket> tiles = mTransport.collectTiles().tiles;
            const double frameMs = nowMs() - t0;
            frameMsSum += frameMs;
            stillFrameMs += frameMs;

            render::WallMosaic mosaic(job.wall, job.options.scale, co.mosaicWidth);
            nlohmann::json ft = nlohmann::json::array();
            for (const auto& p : tiles) {
                mosaic.place(p.frame.col, p.frame.row, p.frame.image, p.frame.level);
                ft.push_back({{"col", p.frame.col},
                              {"row", p.frame.row},
                              {"level", p.frame.level ? nlohmann::json(*p.frame.level)
                                                      : nlohmann::json(nullptr)},
                              {"fallback", p.frame.fallback}});
            }
            const int finest = std::clamp(report.finestLevel, 0, mFallbackLevel);
            const bool full = !st.interacting && (st.waitForLoads || st.targetLevel <= finest);
            if (scripted) {
                writePng(framesDir / fmt::format("frame_{:04}.png", frameCount),
                         mosaic.wallImage());
                writePng(framesDir / fmt::format("levels_{:04}.png", frameCount),
                         mosaic.levelsImage(mManifest.levels));
                frames.push_back({{"frame", frameCount},
                                  {"segment", si},
                                  {"interacting", st.interacting},
                                  {"target", st.targetLevel},
                                  {"full_detail", full},
                                  {"ms", round3(frameMs)},
                                  {"at_ms", round3(t0)},
                                  {"tiles", std::move(ft)}});
            }
            spdlog::debug("frame {}: {} target {}, {:.1f} ms{}", frameCount,
                          st.interacting ? "interacting" : "still", st.targetLevel, frameMs,
                          full ? ", full detail" : "");
            if (refining && full) {
                const double ms = stillFrameMs;
                refinements.push_back({{"segment", si},
                                       {"first_frame", stillStartFrame},
                                       {"frames", frameCount - stillStartFrame + 1},
                                       {"ms", round3(ms)},
                                       {"wall_ms", round3(nowMs() - stillStartMs)}});
                if (scripted)
                    spdlog::info("full detail {:.0f} ms after the view came to rest ({} frames)",
                                 ms, frameCount - stillStartFrame + 1);
                refining = false;
            }
            clock.update(nowMs(), report.readyForNext, report.finestLevel);
            lastTiles = std::move(tiles);
            lastMosaic.emplace(std::move(mosaic));
            ++frameCount;
            if (seg.untilRefined && full) break;
        }
    }
    mTransport.finish();

    const auto wallPng = job.outDir / "wall.png", levelsPng = job.outDir / "levels.png",
               statsJson = job.outDir / "stats.json";
    writePng(wallPng, lastMosaic->wallImage());
    writePng(levelsPng, lastMosaic->levelsImage(mManifest.levels));

    nlohmann::json tiles = nlohmann::json::array();
    int withData = 0;
    double renderSum = 0;
    for (const auto& p : lastTiles) {
        tiles.push_back(tileJson(p));
        if (p.frame.level) {
            ++withData;
            renderSum += p.frame.renderMs;
        }
    }
    nlohmann::json j;
    j["store"] = job.storeDir.string();
    j["dims"] = vec(mManifest.dims);
    j["levels"] = mManifest.levels;
    j["wall"] = job.wall.name;
    j["view"] = job.view.toJson();
    j["budget"] = job.plan.budget;
    j["lod"] = view::lodName(job.plan.lod);
    j["method"] = std::string(render::methodName(job.options.params.method));
    j["mode"] = std::string(render::modeName(job.options.params.mode));
    j["tf"] = job.tf.name();
    const std::array<double, 2> window = render::windowOf(render::volumeInfo(mManifest), job.tf);
    j["window"] = window;
    j["scale"] = job.options.scale;
    j["renderer"] = mRenderer;
    j["gl"] = mGl;
    j["ranks"] = mTransport.ranks();
    j["fallback_level"] = mFallbackLevel;
    j["refine_ms"] = co.refineMs;
    j["tiles"] = std::move(tiles);
    j["tiles_rendered"] = lastTiles.size();
    j["tiles_with_data"] = withData;
    j["mean_render_ms"] = round3(withData ? renderSum / withData : 0);
    j["frame_count"] = frameCount;
    j["mean_frame_ms"] = round3(frameCount ? frameMsSum / double(frameCount) : 0);
    if (scripted) {
        j["camera_path"] = co.cameraPath.string();
        j["frames"] = std::move(frames);
    }
    j["refinements"] = std::move(refinements);
    j["total_ms"] = round3(nowMs());
    for (const auto& [k, v] : extraStats.items()) j[k] = v;
    writeFileAtomic(statsJson, j.dump(2) + "\n");
    // As RenderJob: the transfer function over the window the nodes used, for other tools.
    writeFileAtomic(job.outDir / "tf.json", job.tf.toParaView(window[0], window[1]).dump(1) + "\n");

    fmt::print("rendered {} tiles of the {} wall ({} with data) on {} rank{}, renderer {} ({})\n",
               lastTiles.size(), job.wall.name, withData, mTransport.ranks(),
               mTransport.ranks() == 1 ? "" : "s", mRenderer, mGl);
    fmt::print("  {} frame{}, mean {:.1f} ms per frame; total {:.1f} s\n", frameCount,
               frameCount == 1 ? "" : "s", frameCount ? frameMsSum / double(frameCount) : 0.0,
               nowMs() / 1000);
    fmt::print("  wall:   {}\n  levels: {}\n  stats:  {}\n", wallPng.string(), levelsPng.string(),
               statsJson.string());
    if (scripted) fmt::print("  frames: {}/frame_<n>.png, levels_<n>.png\n", framesDir.string());
    if (job.writeTiles) fmt::print("  tiles:  {}/tile_<col>_<row>.png\n", job.outDir.string());
    return 0;
}

}  // namespace voxwall::node
