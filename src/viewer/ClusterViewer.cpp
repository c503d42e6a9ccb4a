// ClusterViewer.cpp — the cluster front-end's loop: input, frame states, the refinement clock,
// the control window's mosaic and HUD, the event log.
#include "voxwall/viewer/ClusterViewer.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <deque>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "Hud.h"
#include "voxwall/cluster/RefinementClock.h"
#include "voxwall/cluster/TileLoader.h"
#include "voxwall/render/GlfwWindow.h"
#include "voxwall/render/ImagePresenter.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/WallMosaic.h"
#include "voxwall/viewer/EventLog.h"
#include "voxwall/viewer/InputScript.h"
#include "voxwall/viewer/Interaction.h"

namespace voxwall::viewer {

namespace {

constexpr double kIdleFrameMs = 1000.0 / 60;  // present at most this often when nothing changes
/// At rest the nodes still get a frame this often: their windows stay responsive, and their
/// prefetch progress reaches the HUD. The frame is the last one, which the nodes reuse.
constexpr double kHeartbeatMs = 200;

store::ReadStats minus(const store::ReadStats& a, const store::ReadStats& b) {
    return {a.bytesRead - b.bytesRead, a.bricksRead - b.bricksRead, a.bricksEmpty - b.bricksEmpty,
            a.cacheHits - b.cacheHits, a.cacheMisses - b.cacheMisses};
}

class Front {
  public:
    Front(cluster::FrameTransport& transport, const cluster::ClusterInfo& info,
          const store::Manifest& manifest, const ViewerOptions& o, double tileScale)
        : mTransport(transport),
          mInfo(info),
          mManifest(manifest),
          mO(o),
          mIn(o.view, o.params, o.tf, o.settleMs, o.hud, o.levelOverlay),
          mClock(info.fallbackLevel, o.refineMs),
          mMosaic(mO.wall, tileScale, std::max(1, int(std::lround(controlWindowFactor(o) *
                                                                   o.wall.canvasPx()[0])))) {
        if (!o.script.empty()) mScript = InputScript::load(o.script);
        mLog.open(o.log);
        const render::Image wall = mMosaic.wallImage();
        mWallW = wall.width;
        mWallH = wall.height;
        mStripH = (render::bitmapTextHeight() + 6) * std::max(1, mWallW / 600) * 2;
        mTextScale = mWallW >= 1200 ? 2 : 1;
        render::WindowPlacement place;
        if (o.besideTileWindows) place.position = std::array<int, 2>{mWallW + 16, 0};
        mWindow = std::make_unique<render::GlfwWindow>(
            mWallW, mWallH + mStripH,
            fmt::format("voxwall view: {} wall, {} ranks", o.wall.name, info.ranks), place);
        mPresenter = std::make_unique<render::ImagePresenter>();
        mIn.attach(*mWindow, double(mWallH) / (mWallH + mStripH));
        mSummary.gl = info.gl;
        mSummary.fallbackLevel = info.fallbackLevel;
        mLog.write("start", {{"wall", o.wall.name},
                             {"tiles", o.wall.tiles.size()},
                             {"ranks", info.ranks},
                             {"window", {mWallW, mWallH + mStripH}},
                             {"factor", mMosaic.factor()},
                             {"gl", info.gl},
                             {"control", mWindow->description()},
                             {"levels", manifest.levels},
                             {"cacheBytes", o.cacheBytes},
                             {"refineMs", o.refineMs},
                             {"assignment", info.assignment}});
        mLog.write("fallback", {{"level", info.fallbackLevel}});
        spdlog::info("view: {} wall ({} tiles) on {} render nodes; control window {}x{}; {}",
                     o.wall.name, o.wall.tiles.size(), info.ranks - 1, mWallW, mWallH + mStripH,
                     info.gl);
    }

    ViewerSummary run();

  private:
    void handle(const InputEvent& e, double now);
    void frame(double now);
    void compose();
    void drawHud(render::Image& img);
    render::Image wallPicture() const {
        return mIn.levelOverlay ? mMosaic.levelsImage(mManifest.levels) : mMosaic.wallImage();
    }
    void screenshot(const std::filesystem::path& file, bool wholeWindow);
    InputScript::Status status() const {
        InputScript::Status st;
        st.refined = !mIn.interacting && !mIn.dragging && !mRefining && mClock.refined();
        st.idle = st.refined && !mNodes.loading && !mNodes.prefetching;
        return st;
    }
    double fps() const {
        if (mPresentTimes.size() < 2) return 0;
        return 1000.0 * double(mPresentTimes.size() - 1) /
               std::max(1e-3, mPresentTimes.back() - mPresentTimes.front());
    }

    cluster::FrameTransport& mTransport;
    const cluster::ClusterInfo& mInfo;
    const store::Manifest& mManifest;
    const ViewerOptions& mO;
    EventLog mLog;
    std::optional<InputScript> mScript;
    Interaction mIn;
    cluster::RefinementClock mClock;
    render::WallMosaic mMosaic;
    std::unique_ptr<render::GlfwWindow> mWindow;
    std::unique_ptr<render::ImagePresenter> mPresenter;
    int mWallW = 1, mWallH = 1, mStripH = 0, mTextScale = 1;

    // Frames sent.
    int64_t mFrameNo = 0;
    bool mTfDirty = true, mParamsDirty = true;
    std::string mLastKey;
    double mLastFrameMs = -1e9, mLastRenderMs = 0;
    std::vector<cluster::TilePacket> mTiles;
    cluster::NodeStats mNodes, mAtRelease, mAtStep;
    // Refinement after a release.
    bool mRefining = false;
    int mShownTarget = INT_MAX;  ///< the finest target drawn since the release
    double mReleaseMs = 0;

    ViewerSummary mSummary;
    double mFallbackMsSum = 0;
    std::deque<double> mPresentTimes;
    render::Image mComposed;
    bool mComposeDirty = true;
};

void Front::handle(const InputEvent& e, double now) {
    const auto c = mIn.apply(e, now, double(mWallW) / mWallH, mSummary.frames);
    if (c.began) {
        mRefining = false;
        mLog.write("interaction", {{"frame", mSummary.frames}});
    }
    if (c.tf) mTfDirty = true;
    if (c.params) mParamsDirty = true;
    if (c.display) mComposeDirty = true;
    if (c.key) mLog.write("key", mIn.keyState(e.key));
}

void Front::frame(double now) {
    cluster::FrameState st;
    st.frame = mFrameNo;
    st.view = mIn.view;
    st.interacting = mIn.interacting;
    st.targetLevel = mClock.target();
    if (mTfDirty) st.tf = render::TransferFunction::resolve(mIn.tfName());
    if (mParamsDirty) {
        st.method = mIn.params.method;
        st.mode = mIn.params.mode;
    }
    nlohmann::json keyJson{{"view", st.view.toJson()},
                           {"interacting", st.interacting},
                           {"target", st.targetLevel}};
    const std::string key = keyJson.dump();
    const bool same = !st.tf && !st.method && key == mLastKey;
    // At rest (nothing changed, the clock has nothing to step): heartbeats only.
    if (same && (mIn.interacting || mClock.refined()) && now - mLastFrameMs < kHeartbeatMs) return;

    const auto t0 = std::chrono::steady_clock::now();
    const cluster::NodeReport report = mTransport.runFrame(st);
    cluster::FrameTiles got = mTransport.collectTiles();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    mTfDirty = mParamsDirty = false;
    mLastKey = key;
    mLastFrameMs = now;
    mNodes = got.nodes;
    mTiles = std::move(got.tiles);
    for (const auto& p : mTiles) mMosaic.place(p.frame.col, p.frame.row, p.frame.image, p.frame.level);
    mComposeDirty = true;
    ++mFrameNo;
    const bool fallback = st.interacting || st.targetLevel >= mInfo.fallbackLevel;
    if (!same) {  // else a heartbeat, or waiting for loads: the same picture
        mLastRenderMs = ms;
        ++mSummary.renderedFrames;
        if (fallback) {
            ++mSummary.fallbackFrames;
            mFallbackMsSum += ms;
            mSummary.maxFallbackMs = std::max(mSummary.maxFallbackMs, ms);
        }
        mLog.write("frame", {{"frame", mSummary.frames},
                             {"shown", fallback ? "fallback" : "tiles"},
                             {"level", fallback ? mInfo.fallbackLevel : st.targetLevel},
                             {"target", st.targetLevel},
                             {"dragging", mIn.dragging},
                             {"interacting", st.interacting},
                             {"ms", ms}});
    }
    if (st.interacting) return;
    if (mRefining && !fallback && st.targetLevel < mShownTarget) {
        // A refinement step, drawn on every tile of every node in this frame.
        mShownTarget = st.targetLevel;
        ++mSummary.refineSteps;
        nlohmann::json levels = nlohmann::json::array();
        for (const auto& p : mTiles)
            levels.push_back(p.frame.level ? nlohmann::json(*p.frame.level) : nlohmann::json(nullptr));
        const store::ReadStats read = minus(mNodes.refine, mAtStep.refine);
        mAtStep = mNodes;
        mLog.write("refine", {{"refinement", mSummary.refinements},
                              {"frame", mSummary.frames},
                              {"level", st.targetLevel},
                              {"tileLevels", std::move(levels)},
                              {"stats", hud::statsJson(read)},
                              {"ms", ms},
                              {"sinceReleaseMs", now - mReleaseMs}});
        spdlog::info("refine: level {}: cache hits {}, misses {}, read {} in {} bricks", st.targetLevel,
                     read.cacheHits, read.cacheMisses, hud::megabytes(read.bytesRead), read.bricksRead);
    }
    mClock.update(now, report.readyForNext, report.finestLevel);
    if (mRefining && mClock.refined() && mClock.target() >= st.targetLevel) {
        const store::ReadStats read = minus(mNodes.refine, mAtRelease.refine);
        mLog.write("refined", {{"refinement", mSummary.refinements},
                               {"level", st.targetLevel},
                               {"stats", hud::statsJson(read)},
                               {"sinceReleaseMs", now - mReleaseMs}});
        spdlog::info("refined in {:.0f} ms: read {} ({} cache hits, {} misses)", now - mReleaseMs,
                     hud::megabytes(read.bytesRead), read.cacheHits, read.cacheMisses);
        mRefining = false;
    }
}

void Front::drawHud(render::Image& img) {
    const int sc = mTextScale;
    const int f = mInfo.fallbackLevel, target = mClock.target();
    std::vector<std::string> lines;
    if (mIn.interacting)
        lines.push_back(fmt::format("FALLBACK L{}  MOVING", f));
    else if (mClock.refined())
        lines.push_back(fmt::format("LEVEL {}  DONE{}", std::min(target, f),
                                    mNodes.prefetching ? "  PREFETCHING" : ""));
    else if (target >= f)
        lines.push_back(fmt::format("FALLBACK L{}  LOADING L{}", f, target - 1));
    else
        lines.push_back(fmt::format("LEVEL {}  LOADING L{}", target, target - 1));
    lines.push_back(fmt::format("FPS {:.1f}  FRAME {:.1f} MS  {} RANKS", fps(), mLastRenderMs,
                                mInfo.ranks));
    lines.push_back(hud::upper(fmt::format("{}  {}  TF {}", render::methodName(mIn.params.method),
                                           render::modeName(mIn.params.mode), mIn.tfName())));
    lines.push_back(fmt::format("CACHE HITS {}  MISSES {}  READ {}", mNodes.refine.cacheHits,
                                mNodes.refine.cacheMisses, hud::megabytes(mNodes.refine.bytesRead)));
    lines.push_back(fmt::format("CACHE {} / {}  PREFETCH {}", hud::megabytes(mNodes.cacheBytes),
                                hud::megabytes(mNodes.cacheLimit),
                                hud::megabytes(mNodes.prefetch.bytesRead)));
    if (!mIn.levelOverlay) {  // the overlay labels every tile already
        const double k = mMosaic.factor();
        const bool loadingNow = !mIn.interacting && !mClock.refined();
        for (const auto& p : mTiles) {
            const auto px = mO.wall.tileRectPx(mO.wall.tile(p.frame.col, p.frame.row));
            const int x = int(std::lround(px.x * k)), y = int(std::lround(px.y * k));
            const int w = int(std::lround(px.right() * k)) - x;
            std::string label = !p.frame.level  ? std::string("NO DATA")
                                : p.frame.fallback ? std::string("FALLBACK")
                                                   : fmt::format("L{}", *p.frame.level);
            // Still refining: a tile at the target (or on the fallback) may get the next level.
            const bool loading = loadingNow && p.frame.level &&
                                 (p.frame.fallback || *p.frame.level <= target);
            if (loading) {
                const std::string full = fmt::format("{} (L{})", label, target - 1);
                if (render::bitmapTextWidth(full, sc) + 6 * sc <= w) label = full;
            }
            hud::tileLabel(img, x, y, label,
                           loading ? hud::kLoading : p.frame.level ? hud::kText : hud::kDim, sc);
        }
    }
    hud::box(img, lines, sc);
}

void Front::compose() {
    mComposed = hud::window(wallPicture(), mWallH, mStripH, !mIn.levelOverlay);
    if (mIn.hud) drawHud(mComposed);
    mComposeDirty = false;
}

void Front::screenshot(const std::filesystem::path& file, bool wholeWindow) {
    render::writePng(file, wholeWindow ? mComposed : wallPicture());
    mLog.write("screenshot", {{"file", file.string()},
                              {"frame", mSummary.frames},
                              {"fallback", mIn.interacting},
                              {"window", wholeWindow}});
    spdlog::info("screenshot: {}", file.string());
}

ViewerSummary Front::run() {
    mIn.startSettled();  // the start-up view counts as a finished interaction
    while (!mIn.quit && !mWindow->shouldClose()) {
        const double now = mLog.nowMs();
        mWindow->pollEvents();
        std::vector<InputEvent> events = mIn.takePending();
        if (mScript) {
            auto scripted = mScript->poll(now / 1000.0, status());
            events.insert(events.end(), scripted.begin(), scripted.end());
        }
        for (const auto& e : events) handle(e, now);
        if (mIn.settled(now)) {
            mIn.refining();
            mClock.interact(now);  // refineMs counts from the release
            mRefining = true;
            mShownTarget = INT_MAX;
            mReleaseMs = now;
            mAtRelease = mAtStep = mNodes;
            ++mSummary.refinements;
            mLog.write("refine-start", {{"refinement", mSummary.refinements},
                                        {"frame", mSummary.frames},
                                        {"startLevel", std::max(0, mInfo.fallbackLevel - 1)},
                                        {"view", mIn.view.toJson()}});
        }
        if (mIn.interacting) mClock.interact(now);
        frame(now);

        if (mIn.hud) mComposeDirty = true;  // fps and loading state change between frames
        if (mComposeDirty) compose();
        for (const auto& [file, whole] : mIn.screenshots) screenshot(file, whole);
        mIn.screenshots.clear();
        const auto fb = mWindow->framebufferSize();
        mWindow->makeCurrent();
        mPresenter->present(mComposed, fb[0], fb[1]);
        mWindow->swapBuffers();
        ++mSummary.frames;
        mPresentTimes.push_back(mLog.nowMs());
        while (mPresentTimes.size() > 2 && mPresentTimes.back() - mPresentTimes.front() > 1000)
            mPresentTimes.pop_front();
        if (mO.frames > 0 && mSummary.frames >= mO.frames) break;
        const double spent = mLog.nowMs() - now;
        if (!mIn.dragging && spent < kIdleFrameMs)
            std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(kIdleFrameMs - spent));
    }
    if (!mO.screenshot.empty()) screenshot(mO.screenshot, false);
    mTransport.finish();
    auto& s = mSummary;
    s.meanFallbackMs = s.fallbackFrames ? mFallbackMsSum / s.fallbackFrames : 0;
    s.refineStats = mNodes.refine;
    s.prefetchStats = mNodes.prefetch;
    s.cache.bytesCached = mNodes.cacheBytes;
    s.cache.evictions = mNodes.evictions;
    mLog.write("exit", {{"frames", s.frames},
                        {"renderedFrames", s.renderedFrames},
                        {"fallbackFrames", s.fallbackFrames},
                        {"maxFallbackMs", s.maxFallbackMs},
                        {"meanFallbackMs", s.meanFallbackMs},
                        {"refinements", s.refinements},
                        {"refineSteps", s.refineSteps},
                        {"refineStats", hud::statsJson(s.refineStats)},
                        {"prefetchStats", hud::statsJson(s.prefetchStats)},
                        {"bytesCached", s.cache.bytesCached},
                        {"evictions", s.cache.evictions}});
    return s;
}

}  // namespace

double controlWindowFactor(const ViewerOptions& options) {
    return std::min(1.0, double(options.windowWidth) / options.wall.canvasPx()[0]);
}

ViewerSummary runClusterViewer(cluster::FrameTransport& transport, const cluster::ClusterInfo& info,
                               const store::Manifest& manifest, const ViewerOptions& options,
                               double tileScale) {
    Front front(transport, info, manifest, options, tileScale);
    return front.run();
}

}  // namespace voxwall::viewer
