// TileLoader.cpp — progressive tile loads on a background thread.
#include "TileLoader.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <optional>

#include "voxwall/core/Error.h"
#include "voxwall/render/FallbackTexture.h"
#include "voxwall/store/ProgressiveBox.h"

namespace voxwall::cluster {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Box3i widenForLevel(const Box3i& box, int level, Vec3i dims) {
    const int64_t s = int64_t{1} << level;
    Box3i b{{(box.lo.x / s - 1) * s, (box.lo.y / s - 1) * s, (box.lo.z / s - 1) * s},
            {(ceilDiv(box.hi.x, s) + 1) * s, (ceilDiv(box.hi.y, s) + 1) * s,
             (ceilDiv(box.hi.z, s) + 1) * s}};
    return intersect(b, {{0, 0, 0}, dims});
}

store::LevelVolume cropLevelVolume(const store::LevelVolume& v, const Box3i& box) {
    VOXWALL_CHECK(v.box.contains(box));
    if (v.box == box) return v;
    store::LevelVolume out;
    out.level = v.level;
    out.sampleType = v.sampleType;
    out.box = box;
    const size_t bps = sampleBytes(v.sampleType);
    const Vec3i s = v.box.size(), d = box.size();
    out.data.resize(size_t(d.product()) * bps);
    const size_t row = size_t(d.x) * bps;
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y) {
            const int64_t sz = box.lo.z - v.box.lo.z + z, sy = box.lo.y - v.box.lo.y + y,
                          sx = box.lo.x - v.box.lo.x;
            std::memcpy(&out.data[size_t((z * d.y + y) * d.x) * bps],
                        &v.data[size_t((sz * s.y + sy) * s.x + sx) * bps], row);
        }
    return out;
}

TileLoader::TileLoader(const store::VolumeStore& store)
    : mStore(store), mThread([this] { run(); }) {}

TileLoader::~TileLoader() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
        ++mGeneration;
    }
    mWork.notify_all();
    mThread.join();
}

void TileLoader::start(std::vector<LoadRequest> requests) {
    {
        std::lock_guard lock(mMutex);
        ++mGeneration;
        mResults.clear();
        mPending = std::move(requests);
        mHasWork = true;
    }
    mWork.notify_all();
}

bool TileLoader::stale(uint64_t generation) const {
    std::lock_guard lock(mMutex);
    return generation != mGeneration;
}

bool TileLoader::has(size_t slot, int level) const {
    std::lock_guard lock(mMutex);
    return mResults.count({slot, level}) != 0;
}

LoadedLevel TileLoader::take(size_t slot, int level) {
    std::unique_lock lock(mMutex);
    mDone.wait(lock, [&] { return mError || mResults.count({slot, level}); });
    if (mError) std::rethrow_exception(std::exchange(mError, nullptr));
    LoadedLevel out = std::move(mResults.at({slot, level}));
    for (auto it = mResults.begin(); it != mResults.end();)
        it = it->first.first == slot && it->first.second >= level ? mResults.erase(it)
                                                                  : std::next(it);
    return out;
}

void TileLoader::rethrowIfFailed() {
    std::lock_guard lock(mMutex);
    if (mError) std::rethrow_exception(std::exchange(mError, nullptr));
}

void TileLoader::run() {
    for (;;) {
        std::vector<LoadRequest> requests;
        uint64_t generation;
        {
            std::unique_lock lock(mMutex);
            mWork.wait(lock, [&] { return mStop || mHasWork; });
            if (mStop) return;
            requests = std::move(mPending);
            mHasWork = false;
            generation = mGeneration;
        }
        try {
            load(generation, std::move(requests));
        } catch (...) {
            std::lock_guard lock(mMutex);
            if (generation == mGeneration) mError = std::current_exception();
            mDone.notify_all();
        }
    }
}

void TileLoader::load(uint64_t generation, std::vector<LoadRequest> requests) {
    if (requests.empty()) return;
    const Vec3i dims = mStore.manifest().dims;
    int top = 0, bottom = INT32_MAX;
    for (const auto& r : requests) {
        VOXWALL_CHECK(r.startLevel >= r.finalLevel);
        top = std::max(top, r.startLevel);
        bottom = std::min(bottom, r.finalLevel);
    }
    std::vector<std::optional<store::ProgressiveBox>> boxes(requests.size());
    std::vector<bool> tolerant(requests.size(), false);
    for (int k = top; k >= bottom; --k)
        for (size_t i = 0; i < requests.size(); ++i) {
            const auto& r = requests[i];
            if (k > r.startLevel || k < r.finalLevel) continue;
            if (stale(generation)) return;
            LoadedLevel out;
            const auto t0 = std::chrono::steady_clock::now();
            const Box3i box0 = widenForLevel(r.planBox, k, dims);
            if (!tolerant[i]) {
                try {
                    // The box is widened for the start level: it holds every finer level's
                    // widened box, so one ProgressiveBox serves all levels of the tile.
                    if (!boxes[i])
                        boxes[i].emplace(mStore, widenForLevel(r.planBox, r.startLevel, dims),
                                         r.startLevel);
                    else
                        boxes[i]->refine();
                    // readBox's level-k box for box0, so the texture is the one WallRenderer makes.
                    const Box3i boxK =
                        intersect(toLevel(box0, k), {{0, 0, 0}, mStore.manifest().levelDims(k)});
                    out.volume = cropLevelVolume(boxes[i]->volume(), boxK);
                } catch (const FormatError& e) {
                    // A corrupt brick: from here on this tile reads each level on its own, going
                    // coarser where needed (the single-process renderer's rule).
                    tolerant[i] = true;
                    boxes[i].reset();
                    out.warnings.push_back(fmt::format(
                        "progressive load failed ({}); reading level by level", e.what()));
                }
            }
            if (tolerant[i]) out.volume = render::readLevelOrCoarser(mStore, k, box0, out.warnings);
            out.loadMs = msSince(t0);
            std::lock_guard lock(mMutex);
            if (generation != mGeneration) return;
            mResults[{r.slot, k}] = std::move(out);
            mDone.notify_all();
        }
}

}  // namespace voxwall::cluster
