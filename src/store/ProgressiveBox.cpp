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

template <class T, class C>
void copyOut(const std::vector<C>& brick, Vec3i brickDims, Vec3i origin, const Box3i& region, LevelVolume& out,
             int32_t maxValue) {
    const Vec3i od = out.box.size();
    T* dst = reinterpret_cast<T*>(out.data.data());
    for (int64_t z = region.lo.z; z < region.hi.z; ++z)
        for (int64_t y = region.lo.y; y < region.hi.y; ++y) {
            const C* s = brick.data() + ((z - origin.z) * brickDims.y + (y - origin.y)) * brickDims.x +
                         (region.lo.x - origin.x);
            T* d = dst + ((z - out.box.lo.z) * od.y + (y - out.box.lo.y)) * od.x + (region.lo.x - out.box.lo.x);
            for (int64_t x = 0; x < region.hi.x - region.lo.x; ++x)
                d[x] = T(std::clamp<int32_t>(int32_t(s[x]), 0, maxValue));
        }
}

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
void ProgressiveBox::Impl::load(std::vector<BrickState<C>>& states, int startLevel, ReadStats* stats) {
    const Manifest& m = store->manifest();
    for (const auto& b : m.bricks)
        if (!intersect(b.box, box0).empty()) states.push_back({&b, brickFilePath(store->dir(), b.path), {}, {}});
    std::mutex statsMutex;
    ThreadPool::shared().parallelFor(states.size(), [&](size_t i) {
        auto& s = states[i];
        InputFile in(s.file);
        if (in.size() != s.record->fileBytes())
            fail<FormatError>(s.file, "brick file is {} bytes, the manifest says {} (truncated or replaced?)",
                              in.size(), s.record->fileBytes());
        const uint64_t want = s.record->prefixBytes[size_t(startLevel)];
        std::vector<std::byte> prefix(want);
        in.readAt(0, prefix);
        s.header = parseBrickHeader(prefix, s.file);
        if (s.header.dims != m.brickSize || s.header.levels != m.levels ||
            s.header.sampleBytes != int(sampleBytes(m.sampleType)) || s.header.prefixBytes(startLevel) != want)
            fail<FormatError>(s.file, "brick header disagrees with the manifest");
        // decodeBrick clamps; the coarsest band plus details up to startLevel decode exactly here.
        const size_t sb = size_t(s.header.sampleBytes);
        size_t at = BrickHeader::headerBytes(s.header.levels);
        Vec3i d = ceilDiv(s.header.dims, int64_t{1} << s.header.levels);
        s.low.resize(size_t(d.product()));
        std::vector<C> details, next;
        try {
            wavelet::decodeBand<C>(std::span(prefix).subspan(at, s.header.chunkBytes[0]), wavelet::BandKind::LowPass,
                                   wavelet::lowPlanes(sb), s.low);
            at += s.header.chunkBytes[0];
            for (int j = 1; j <= s.header.levels - startLevel; ++j) {
                details.resize(7 * s.low.size());
                wavelet::decodeBand<C>(std::span(prefix).subspan(at, s.header.chunkBytes[size_t(j)]),
                                       wavelet::BandKind::Detail, wavelet::detailPlanes(sb), details);
                at += s.header.chunkBytes[size_t(j)];
                wavelet::HaarPyramid<C>::inverseStep(s.low, d, details, next);
                s.low.swap(next);
                d = d * 2;
            }
        } catch (const FormatError& e) {
            fail<FormatError>(s.file, "corrupt brick: {}", e.what());
        }
        if (stats) {
            std::lock_guard lock(statsMutex);
            stats->bytesRead += want;
            stats->bricksRead += 1;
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
        std::vector<std::byte> chunk(to - from);
        InputFile(s.file).readAt(from, chunk);
        const Vec3i d = ceilDiv(s.header.dims, int64_t{1} << level);
        std::vector<C> details(7 * s.low.size()), next;
        try {
            wavelet::decodeBand<C>(chunk, wavelet::BandKind::Detail, wavelet::detailPlanes(size_t(s.header.sampleBytes)),
                                   details);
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
            copyOut<uint8_t>(s.low, brickDims, origin, region, volume, maxValue);
        else
            copyOut<uint16_t>(s.low, brickDims, origin, region, volume, maxValue);
    }
}

ProgressiveBox::ProgressiveBox(const VolumeStore& store, const Box3i& box0, int startLevel, ReadStats* stats)
    : mImpl(std::make_unique<Impl>()) {
    const Manifest& m = store.manifest();
    if (startLevel < 0 || startLevel > m.levels)
        throw ValueError(fmt::format("{}: level {} is not in the store (levels 0..{})", store.dir().string(),
                                     startLevel, m.levels));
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

int ProgressiveBox::level() const { return mImpl->level; }
const LevelVolume& ProgressiveBox::volume() const { return mImpl->volume; }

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
