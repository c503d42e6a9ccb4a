#include "voxwall/store/ProgressiveBox.h"

#include <mutex>
#include <variant>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/wavelet/CoefficientCodec.h"
#include "voxwall/wavelet/HaarPyramid.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// One brick being refined: its header, how far the file has been read, and its current low-pass
// (unclamped: clamping happens only on the way out, so lossy stores refine exactly as they decode).
template <class C>
struct BrickState {
    const BrickRecord* record = nullptr;
    fs::path file;
    BrickHeader header;
    std::vector<C> low;
};

}  // namespace

struct ProgressiveBox::Impl {
    const VolumeStore* store = nullptr;
    Box3i box0;
    int level = 0;
    LevelVolume volume;
    std::variant<std::vector<BrickState<int16_t>>, std::vector<BrickState<int32_t>>> bricks;

    template <class C>
    void load(std::vector<BrickState<C>>& states, int startLevel, ReadStats* stats);
    template <class C>
    void step(std::vector<BrickState<C>>& states, ReadStats* stats);
    template <class C>
    void assemble(const std::vector<BrickState<C>>& states);
};

template <class C>
void ProgressiveBox::Impl::load(std::vector<BrickState<C>>& states, int startLevel,
                                ReadStats* stats) {
    const Manifest& m = store->manifest();
    for (const auto& b : m.bricks)
        if (!intersect(b.box, box0).empty())
            states.push_back({&b, brickFilePath(store->dir(), b.path), {}, {}});
    std::mutex statsMutex;
    ThreadPool::shared().parallelFor(states.size(), [&](size_t i) {
        auto& s = states[i];
        ReadStats local;
        auto prefix = store->readPrefix(*s.record, startLevel, &local);
        s.header = prefix.header;
        s.low = decodeBrick<C>(prefix.bytes, s.header, startLevel, m.sampleType, s.file,
                               /*clamp=*/false);
        if (stats) {
            std::lock_guard lock(statsMutex);
            *stats += local;  // a prefix read: bytes and bricks only
        }
    });
    level = startLevel;
}

template <class C>
void ProgressiveBox::Impl::step(std::vector<BrickState<C>>& states, ReadStats* stats) {
    const int finer = level - 1;
    std::mutex statsMutex;
    ThreadPool::shared().parallelFor(states.size(), [&](size_t i) {
        auto& s = states[i];
        // Only the chunk that refines `level` to `finer`: bytes [prefix(level), prefix(finer)).
        const uint64_t from = s.header.prefixBytes(level), to = s.header.prefixBytes(finer);
        // The header's sizes were checked against the manifest for the level first read only:
        // the finer prefix must be the manifest's too (bounded by the file's real size).
        if (to != s.record->prefixBytes[size_t(finer)] || to < from)
            fail<FormatError>(s.file, "brick header disagrees with the manifest");
        std::vector<std::byte> chunk(to - from);
        InputFile(*store->storeDir(), brickFileName(s.record->path)).readAt(from, chunk);
        const Vec3i d = ceilDiv(s.header.dims, int64_t{1} << level);
        std::vector<C> details(7 * s.low.size()), next;
        try {
            wavelet::decodeBand<C>(chunk, wavelet::BandKind::Detail,
                                   wavelet::detailPlanes(size_t(s.header.sampleBytes)), details);
        } catch (const FormatError& e) {
            fail<FormatError>(s.file, "corrupt brick: {}", e.what());
        }
        wavelet::HaarPyramid<C>::inverseStep(s.low, d, details, next);
        s.low.swap(next);
        if (stats) {
            std::lock_guard lock(statsMutex);
            stats->bytesRead += chunk.size();
            stats->bricksRead += 1;
        }
    });
    level = finer;
}

template <class C>
void ProgressiveBox::Impl::assemble(const std::vector<BrickState<C>>& states) {
    const Manifest& m = store->manifest();
    volume.level = level;
    volume.sampleType = m.sampleType;
    volume.box = intersect(toLevel(box0, level), {{0, 0, 0}, m.levelDims(level)});
    volume.data.assign(size_t(volume.box.volume()) * sampleBytes(m.sampleType), std::byte{0});
    const Vec3i brickDims = ceilDiv(m.brickSize, int64_t{1} << level);
    const int32_t maxValue = int32_t(sampleMax(m.sampleType));
    for (const auto& s : states) {
        const Vec3i origin{s.record->index.x * brickDims.x, s.record->index.y * brickDims.y,
                           s.record->index.z * brickDims.z};
        const Box3i region = intersect(volume.box, {origin, origin + brickDims});
        if (m.sampleType == SampleType::UInt8)
            copyBrickRegion(s.low.data(), brickDims, origin, region,
                            reinterpret_cast<uint8_t*>(volume.data.data()), volume.box, maxValue);
        else
            copyBrickRegion(s.low.data(), brickDims, origin, region,
                            reinterpret_cast<uint16_t*>(volume.data.data()), volume.box, maxValue);
    }
}

ProgressiveBox::ProgressiveBox(const VolumeStore& store, const Box3i& box0, int startLevel,
                               ReadStats* stats)
    : mImpl(std::make_unique<Impl>()) {
    const Manifest& m = store.manifest();
    if (startLevel < 0 || startLevel > m.levels)
        throw ValueError(fmt::format("{}: level {} is not in the store (levels 0..{})",
                                     store.dir().string(), startLevel, m.levels));
    if (m.channelCount() > 1)
        throw ValueError(fmt::format(
            "{}: progressive refinement reads single-channel stores, this one has {} channels "
            "(extract --channel K or convert --channel K gives one)",
            store.dir().string(), m.channelCount()));
    mImpl->store = &store;
    mImpl->box0 = intersect(box0, m.volumeBox());
    if (m.sampleType == SampleType::UInt8)
        mImpl->bricks = std::vector<BrickState<int16_t>>{};
    else
        mImpl->bricks = std::vector<BrickState<int32_t>>{};
    std::visit(
        [&](auto& states) {
            mImpl->load(states, startLevel, stats);
            mImpl->assemble(states);
        },
        mImpl->bricks);
}

ProgressiveBox::~ProgressiveBox() = default;
ProgressiveBox::ProgressiveBox(ProgressiveBox&&) noexcept = default;
ProgressiveBox& ProgressiveBox::operator=(ProgressiveBox&&) noexcept = default;

int ProgressiveBox::level() const {
    return mImpl->level;
}
const LevelVolume& ProgressiveBox::volume() const {
    return mImpl->volume;
}

void ProgressiveBox::refine(ReadStats* stats) {
    if (mImpl->level <= 0) throw ValueError("already at level 0: nothing to refine");
    std::visit(
        [&](auto& states) {
            mImpl->step(states, stats);
            mImpl->assemble(states);
        },
        mImpl->bricks);
}

void ProgressiveBox::refineTo(int target, ReadStats* stats) {
    if (target < 0 || target > mImpl->level)
        throw ValueError(fmt::format("cannot refine from level {} to {}", mImpl->level, target));
    while (mImpl->level > target) refine(stats);
}

}  // namespace voxwall::store
