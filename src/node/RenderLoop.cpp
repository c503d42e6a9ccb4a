// RenderLoop.cpp — the render front-end's frames, refinement steps, mosaics, the outputs and the
// summary.
#include "voxwall/node/RenderLoop.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/node/LevelVolumes.h"
#include "voxwall/node/RefinementClock.h"
#include "voxwall/node/RenderBounds.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/view/PlanJson.h"

namespace voxwall::node {

namespace {

using Clock = std::chrono::steady_clock;
double round3(double v) {
    return std::round(v * 1000.0) / 1000.0;
}
nlohmann::json tileJson(const TilePacket& p) {
    const auto& f = p.frame;
    nlohmann::json t = view::tileJson(f.col, f.row, f.level, f.box, f.voxels);
    t.update({{"width", p.width},
              {"height", p.height},
              {"fallback", f.fallback},
              {"finest", f.finest},
              {"clip_ms", round3(f.clipMs)},
              {"load_ms", round3(f.loadMs)},
              {"upload_ms", round3(f.uploadMs)},
              {"render_ms", round3(f.renderMs)},
              {"read_ms", round3(f.readMs)},
              {"warnings", f.warnings},
              {"rank", p.rank},
              {"host", p.host}});
    return t;
}

}  // namespace

/// The frame loop's state: the clock, the frames and refinements so far, the last mosaic.
struct RenderLoop::Loop {
    Loop(const RenderRequest& r, const store::Manifest& m, int fallback)
        : request(r),
          manifest(m),
          scripted(!r.outputs.cameraPath.empty()),
          clock(fallback, r.job.refineMs),
          fallbackLevel(fallback) {
        clock.interact(nowMs());
    }

    double nowMs() const {
        return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    }

    /// The state of frame i of segment seg; restarts the clock on a new or moving view.
    FrameState nextState(const CameraSegment& seg, int i, double t0) {
        FrameState st;
        st.frame = frameCount;
        st.view = seg.viewAt(i);
        st.interacting = seg.interacting || request.job.fallbackOnly;
        if (st.interacting || st.view != lastView) {
            clock.interact(t0);
            refining = !st.interacting;
            stillStartMs = t0;
            stillFrameMs = 0;
            stillStartFrame = frameCount;
        }
        lastView = st.interacting ? std::nullopt : std::optional(st.view);
        if (!scripted && !st.interacting) {
            // One picture: straight to each tile's final level.
            st.waitForLoads = true;
            st.targetLevel = 0;
        } else {
            st.targetLevel = clock.target();
        }
        if (frameCount == 0) {
            st.tf = request.job.tf;
            st.channels = request.job.channels;
        }
        return st;
    }

    /// Places the tiles, writes the frame's images (camera path) and its stats row; true when
    /// the frame shows every tile at its full detail.
    bool record(const FrameState& st, std::vector<TilePacket> tiles, const NodeReport& report,
                size_t segment, double t0, double frameMs, const std::filesystem::path& framesDir) {
        const auto& job = request.job;
        display::WallMosaic mosaic(job.wall, job.scale, request.outputs.mosaicWidth);
        nlohmann::json ft = nlohmann::json::array();
        for (const auto& p : tiles) {
            mosaic.place(p.frame.col, p.frame.row, p.frame.image, p.frame.level);
            ft.push_back({{"col", p.frame.col},
                          {"row", p.frame.row},
                          {"level", view::orNull(p.frame.level)},
                          {"fallback", p.frame.fallback}});
        }
        const int finest = std::clamp(report.finestLevel, 0, fallbackLevel);
        const bool full = !st.interacting && (st.waitForLoads || st.targetLevel <= finest);
        if (scripted) {
            writePng(framesDir / fmt::format("frame_{:04}.png", frameCount), mosaic.wallImage());
            writePng(framesDir / fmt::format("levels_{:04}.png", frameCount),
                     mosaic.levelsImage(manifest.maxLevel()));
            frames.push_back({{"frame", frameCount},
                              {"segment", segment},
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
            refinements.push_back({{"segment", segment},
                                   {"first_frame", stillStartFrame},
                                   {"frames", frameCount - stillStartFrame + 1},
                                   {"ms", round3(stillFrameMs)},
                                   {"wall_ms", round3(nowMs() - stillStartMs)}});
            if (scripted)
                spdlog::info("full detail {:.0f} ms after the view came to rest ({} frames)",
                             stillFrameMs, frameCount - stillStartFrame + 1);
            refining = false;
        }
        clock.update(nowMs(), report.readyForNext, report.finestLevel);
        lastTiles = std::move(tiles);
        lastMosaic.emplace(std::move(mosaic));
        ++frameCount;
        return full;
    }

    const RenderRequest& request;
    const store::Manifest& manifest;
    const bool scripted;
    const Clock::time_point start = Clock::now();
    RefinementClock clock;
    int fallbackLevel;
    std::optional<view::ViewParams> lastView;  ///< the still view (none while interacting)
    nlohmann::json frames = nlohmann::json::array(), refinements = nlohmann::json::array();
    std::vector<TilePacket> lastTiles;
    std::optional<display::WallMosaic> lastMosaic;
    // stillFrameMs: the frames' own time since the view came to rest, without the front-end's
    // mosaics and PNG files (a wall shows frames, it does not write them).
    double frameMsSum = 0, stillStartMs = 0, stillFrameMs = 0;
    int64_t frameCount = 0, stillStartFrame = 0;
    bool refining = false;
};

RenderLoop::RenderLoop(const RenderRequest& request, const store::Manifest& manifest,
                       FrameTransport& transport, NodesInfo nodes)
    : mRequest(request), mManifest(manifest), mTransport(transport), mNodes(std::move(nodes)) {}

void RenderLoop::makeFolders(bool scripted) const {
    const auto& out = mRequest.outputs.outDir;
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec || !std::filesystem::is_directory(out))
        fail<IoError>(out, "cannot create the output folder");
    if (scripted) {
        std::filesystem::create_directories(out / "frames", ec);
        if (ec) fail<IoError>(out / "frames", "cannot create the frames folder");
    }
}

void RenderLoop::checkDisk(int64_t framesLeft) const {
    // The first frame's two PNG files measure what each frame of the path costs on disk.
    const auto dir = mRequest.outputs.outDir / "frames";
    std::error_code ec;
    const uint64_t bytes = std::filesystem::file_size(dir / "frame_0000.png", ec) +
                           std::filesystem::file_size(dir / "levels_0000.png", ec);
    if (!ec) checkFramesFitDisk(dir, framesLeft, bytes, freeDiskBytes(dir));
}

RenderSummary RenderLoop::run(bool quiet) {
    const auto& job = mRequest.job;
    const auto& co = mRequest.outputs;
    Loop loop(mRequest, mManifest, mNodes.fallbackLevel);
    const CameraPath path =
        loop.scripted ? CameraPath::load(co.cameraPath, job.view) : CameraPath::single(job.view);
    makeFolders(loop.scripted);
    int64_t pathFrames = 0;
    for (const auto& seg : path.segments()) pathFrames += seg.frames;
    for (size_t si = 0; si < path.segments().size(); ++si) {
        const auto& seg = path.segments()[si];
        for (int i = 0; i < seg.frames; ++i) {
            const double t0 = loop.nowMs();
            const FrameState st = loop.nextState(seg, i, t0);
            const NodeReport report = mTransport.runFrame(st);
            std::vector<TilePacket> tiles = mTransport.collectTiles().tiles;
            const double frameMs = loop.nowMs() - t0;
            loop.frameMsSum += frameMs;
            loop.stillFrameMs += frameMs;
            const bool full =
                loop.record(st, std::move(tiles), report, si, t0, frameMs, co.outDir / "frames");
            if (loop.scripted && loop.frameCount == 1) checkDisk(pathFrames - 1);
            if (seg.untilRefined && full) break;
        }
    }
    mTransport.finish();
    RenderSummary s = writeOutputs(loop);
    if (!quiet) printSummary(s, job.wall.name);
    return s;
}

RenderSummary RenderLoop::writeOutputs(const Loop& loop) const {
    const auto& job = mRequest.job;
    RenderSummary s;
    const auto& out = mRequest.outputs;
    s.wallPng = out.outDir / "wall.png";
    s.levelsPng = out.outDir / "levels.png";
    s.statsJson = out.outDir / "stats.json";
    if (loop.scripted) s.framesDir = out.outDir / "frames";
    if (out.writeTiles) s.tilesDir = out.outDir;
    writePng(s.wallPng, loop.lastMosaic->wallImage());
    writePng(s.levelsPng, loop.lastMosaic->levelsImage(mManifest.maxLevel()));

    nlohmann::json tiles = nlohmann::json::array();
    double renderSum = 0;
    for (const auto& p : loop.lastTiles) {
        tiles.push_back(tileJson(p));
        if (s.tilesRendered++ == 0) s.tileWidth = p.width, s.tileHeight = p.height;
        if (p.frame.level) {
            ++s.tilesWithData;
            renderSum += p.frame.renderMs;
        }
    }
    s.ranks = mTransport.ranks();
    s.frames = loop.frameCount;
    s.meanRenderMs = s.tilesWithData ? renderSum / s.tilesWithData : 0;
    s.meanFrameMs = s.frames ? loop.frameMsSum / double(s.frames) : 0;
    s.method = render::methodName(job.params.method);
    s.mode = render::modeName(job.params.mode);
    s.renderer = mNodes.renderer;
    s.gl = mNodes.gl;

    nlohmann::json j = view::planHeadJson(job.storeDir.string(), mManifest, job.wall.name, job.view,
                                          job.plan.budget, view::lodName(job.plan.lod));
    j["method"] = s.method;
    j["mode"] = s.mode;
    j["tf"] = job.tf.name();
    j["interpretation"] = io::toString(mManifest.interpretation);
    if (mManifest.channelCount() > 1) {
        nlohmann::json ch = nlohmann::json::array();
        std::vector<std::string> shown;
        const bool multi = mManifest.interpretation == io::Interpretation::Multichannel;
        for (int c = 0; c < mManifest.channelCount(); ++c) {
            const auto& sc = mManifest.channels[size_t(c)];
            const bool on = !multi || job.channels.shown(c);
            ch.push_back({{"index", c},
                          {"name", sc.name},
                          {"colour", store::colourText(sc.colour)},
                          {"shown", on}});
            if (on) shown.push_back(fmt::format("{} {}", c, sc.name));
        }
        j["channels"] = std::move(ch);
        if (multi) {
            j["blend"] = render::blendName(job.channels.blend);
            s.channels = fmt::format("multichannel: {} ({})", fmt::join(shown, ", "),
                                     render::blendName(job.channels.blend));
        } else {
            s.channels = io::toString(mManifest.interpretation);
        }
    }
    const auto window = render::windowOf(volumeInfo(mManifest), job.tf);
    j["window"] = window;
    j["scale"] = job.scale;
    j["renderer"] = s.renderer;
    j["gl"] = s.gl;
    j["ranks"] = s.ranks;
    j["fallback_level"] = mNodes.fallbackLevel;
    j["refine_ms"] = job.refineMs;
    j["tiles"] = std::move(tiles);
    j["tiles_rendered"] = s.tilesRendered;
    j["tiles_with_data"] = s.tilesWithData;
    j["mean_render_ms"] = round3(s.meanRenderMs);
    j["frame_count"] = s.frames;
    j["mean_frame_ms"] = round3(s.meanFrameMs);
    if (loop.scripted) {
        j["camera_path"] = out.cameraPath.string();
        j["frames"] = loop.frames;
    }
    j["refinements"] = loop.refinements;
    s.totalMs = loop.nowMs();
    j["total_ms"] = round3(s.totalMs);
    for (const auto& [k, v] : extraStats.items()) j[k] = v;
    writeFileAtomic(s.statsJson, j.dump(2) + "\n");
    // The transfer function over the window the nodes used, for other tools (ParaView, VTK).
    writeFileAtomic(out.outDir / "tf.json", job.tf.toParaView(window[0], window[1]).dump(1) + "\n");
    return s;
}

void printSummary(const RenderSummary& s, const std::string& wallName) {
    fmt::print(
        "rendered {} tiles of the {} wall ({} with data) with {} / {} on {} rank{}, "
        "renderer {} ({})\n",
        s.tilesRendered, wallName, s.tilesWithData, s.method, s.mode, s.ranks,
        s.ranks == 1 ? "" : "s", s.renderer, s.gl);
    fmt::print(
        "  mean render {:.1f} ms per tile at {}x{} px; {} frame{}, mean {:.1f} ms per frame; "
        "total {:.1f} s\n",
        s.meanRenderMs, s.tileWidth, s.tileHeight, s.frames, s.frames == 1 ? "" : "s",
        s.meanFrameMs, s.totalMs / 1000);
    if (!s.channels.empty()) fmt::print("  channels: {}\n", s.channels);
    fmt::print(
        "  wall:   {}\n  levels: {}\n  stats:  {} (and tf.json, the transfer function as "
        "ParaView JSON)\n",
        s.wallPng.string(), s.levelsPng.string(), s.statsJson.string());
    if (!s.framesDir.empty())
        fmt::print("  frames: {}/frame_<n>.png, levels_<n>.png\n", s.framesDir.string());
    if (!s.tilesDir.empty()) fmt::print("  tiles:  {}/tile_<col>_<row>.png\n", s.tilesDir.string());
}

}  // namespace voxwall::node
