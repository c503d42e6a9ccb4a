#include "voxwall/store/ProgressiveBox.h"

#include <mutex>
#include <variant>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/wavelet/CoefficientCodec.h"
#include "voxwall/wavelet/ColourTransform.h"
#include "voxwall/wavelet/HaarPyramid.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// One brick being refined: its header, how far the file has been read, and its current low-pass
// of every channel (unclamped: clamping happens only on the way out, so lossy stores refine
// exactly as they decode; an RCT brick's channels 0-2 stay Y, Cb, Cr until then).
template <class C>
struct BrickState {
    const BrickRecord* record = nullptr;
    fs::path file;
    BrickHeader header;
    std::vector<std::vector<C>> low;  ///< [channel]
};

}  // namespace

struct ProgressiveBox::Impl {
    const VolumeStore* store = nullptr;
    Box3i box0;
    int level = 0;
    bool upper = false;  ///< at a level above the brick pyramids: no brick states yet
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
    for (const BrickRecord* b : store->bricksTouching(box0))
        states.push_back({b, store->brickFile(*b), {}, {}});
    const int nch = m.channelCount();
    std::mutex statsMutex;
    ThreadPool::shared().parallelFor(states.size(), [&](size_t i) {
        auto& s = states[i];
        ReadStats local;
        auto prefix = store->readPrefix(*s.record, startLevel, &local);
        s.header = prefix.header;
        s.low.resize(size_t(nch));
        for (int c = 0; c < nch; ++c)
            s.low[size_t(c)] = decodeBrick<C>(prefix.bytes, s.header, startLevel, m.sampleType,
                                              s.file, /*clamp=*/false, c);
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
        // Its own file, or its bytes in a shard: inside the brick (the index checked that).
        InputFile(*store->storeDir(), store->index().fileOf(*s.record))
            .readAt(s.record->offset + from, chunk);
        const Vec3i d = ceilDiv(s.header.dims, int64_t{1} << level);
        // The chunk holds band `levels - finer` of channels 0..C-1, one after the other
        // (BrickFile.h); their sizes add up to the chunk (prefixBytes is their sum).
        const size_t nch = s.low.size();
        const size_t band = size_t(s.header.levels - finer);
        std::vector<C> details, next;
        size_t at = 0;
        for (size_t c = 0; c < nch; ++c) {
            const uint64_t bytes = s.header.chunkBytes[band * nch + c];
            if (bytes > chunk.size() - at)
                fail<FormatError>(s.file, "brick header disagrees with the manifest");
            details.assign(7 * s.low[c].size(), C(0));
            try {
                wavelet::decodeBand<C>(
                    std::span(chunk).subspan(at, size_t(bytes)), wavelet::BandKind::Detail,
                    wavelet::detailPlanes(size_t(s.header.sampleBytes)), details);
            } catch (const FormatError& e) {
                fail<FormatError>(s.file, "corrupt brick: {}", e.what());
            }
            at += size_t(bytes);
            wavelet::HaarPyramid<C>::inverseStep(s.low[c], d, details, next);
            s.low[c].swap(next);
        }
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
    const int nch = m.channelCount();
    volume.channels = nch;
    volume.data.assign(size_t(volume.box.volume()) * size_t(nch) * sampleBytes(m.sampleType),
                       std::byte{0});
    const Vec3i brickDims = ceilDiv(m.brickSize, int64_t{1} << level);
    const int32_t maxValue = int32_t(sampleMax(m.sampleType));
    std::vector<C> interleaved;
    for (const auto& s : states) {
        const Vec3i origin{s.record->index.x * brickDims.x, s.record->index.y * brickDims.y,
                           s.record->index.z * brickDims.z};
        const Box3i region = intersect(volume.box, {origin, origin + brickDims});
        const C* brick = s.low[0].data();
        if (nch > 1) {
            // Planar channels to interleaved samples, the colour transform undone (unclamped:
            // copyBrickRegion clamps, as readBox does after the inverse RCT).
            const size_t n = s.low[0].size();
            interleaved.resize(n * size_t(nch));
            for (size_t i = 0; i < n; ++i) {
                C* v = interleaved.data() + i * size_t(nch);
                int c0 = 0;
                if (s.header.rct) {
                    wavelet::rctInverse(s.low[0][i], s.low[1][i], s.low[2][i], v[0], v[1], v[2]);
                    c0 = 3;
                }
                for (int c = c0; c < nch; ++c) v[c] = s.low[size_t(c)][i];
            }
            brick = interleaved.data();
        }
        if (m.sampleType == SampleType::UInt8)
            copyBrickRegion(brick, brickDims, origin, region,
                            reinterpret_cast<uint8_t*>(volume.data.data()), volume.box, maxValue,
                            nch);
        else
            copyBrickRegion(brick, brickDims, origin, region,
                            reinterpret_cast<uint16_t*>(volume.data.data()), volume.box, maxValue,
                            nch);
    }
}

ProgressiveBox::ProgressiveBox(const VolumeStore& store, const Box3i& box0, int startLevel,
                               ReadStats* stats)
    : mImpl(std::make_unique<Impl>()) {
    const Manifest& m = store.manifest();
    if (startLevel < 0 || startLevel > m.maxLevel())
        throw ValueError(fmt::format("{}: level {} is not in the store (levels 0..{})",
                                     store.dir().string(), startLevel, m.maxLevel()));
    mImpl->store = &store;
    mImpl->box0 = intersect(box0, m.volumeBox());
    if (m.sampleType == SampleType::UInt8)
        mImpl->bricks = std::vector<BrickState<int16_t>>{};
    else
        mImpl->bricks = std::vector<BrickState<int32_t>>{};
    if (m.isUpperLevel(startLevel)) {
        // Levels above the bricks hold no details: each is read whole, down to the bricks'
        // coarsest level, from which refinement reads only detail chunks again.
        mImpl->upper = true;
        mImpl->level = startLevel;
        mImpl->volume = store.readBox(startLevel, mImpl->box0, stats);
        return;
    }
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
    if (mImpl->upper) {
        const Manifest& m = mImpl->store->manifest();
        const int finer = mImpl->level - 1;
        if (m.isUpperLevel(finer)) {
            mImpl->volume = mImpl->store->readBox(finer, mImpl->box0, stats);
            mImpl->level = finer;
            return;
        }
        mImpl->upper = false;
        std::visit(
            [&](auto& states) {
                mImpl->load(states, finer, stats);
                mImpl->assemble(states);
            },
            mImpl->bricks);
        return;
    }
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
