#include "UpperLevels.h"

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <optional>
#include <variant>

#include "ShardWriter.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/wavelet/HaarPyramid.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

template <class T>
struct LevelState {
    using Sample = T;
    int level = 0;
    Vec3i dims;                ///< this level's dims
    int64_t inX = 0, inY = 0;  ///< the level below's plane
    std::vector<T> pending;    ///< an input plane waiting for its pair
    bool hasPending = false;
    int64_t produced = 0;  ///< planes of this level made so far (the next one's z)
    std::vector<T> slab;   ///< planes [slabZ0, slabZ0 + slabPlanes) of this level
    int64_t slabZ0 = 0, slabPlanes = 0;
    UpperLevel out;
    int fd = -1;  ///< packed: the level's file, once a brick of it is stored
    std::filesystem::path file;
    uint64_t written = 0;  ///< packed: bytes in it (where the next brick starts)
};

}  // namespace

struct UpperLevelWriter::Impl {
    Manifest manifest;  // dims, type, channels: what the bricks' headers need
    fs::path workDir;
    int zstdLevel = 1;
    ThreadPool* pool = nullptr;
    int nch = 1;
    bool packed = false;  ///< sharded store: one file a level (BrickIndex.h), else a file a brick
    std::variant<std::vector<LevelState<uint8_t>>, std::vector<LevelState<uint16_t>>> levels;

    template <class T>
    void push(std::vector<LevelState<T>>& ls, size_t li, const T* plane);
    template <class T>
    void emit(std::vector<LevelState<T>>& ls, size_t li, const T* a, const T* b);
    template <class T>
    void flush(LevelState<T>& s);
    /// Codes cells [first, first + count) of the slab's grid (y, then x) and stores them.
    template <class T>
    void flushCells(LevelState<T>& s, size_t first, size_t count);
    template <class T>
    void close(LevelState<T>& s);
    ~Impl();
};

template <class T>
void UpperLevelWriter::Impl::push(std::vector<LevelState<T>>& ls, size_t li, const T* plane) {
    LevelState<T>& s = ls[li];
    if (!s.hasPending) {
        std::memcpy(s.pending.data(), plane, s.pending.size() * sizeof(T));
        s.hasPending = true;
        return;
    }
    s.hasPending = false;
    emit(ls, li, s.pending.data(), plane);
}

template <class T>
void UpperLevelWriter::Impl::emit(std::vector<LevelState<T>>& ls, size_t li, const T* a,
                                  const T* b) {
    LevelState<T>& s = ls[li];
    const size_t planeSamples = size_t(s.dims.x * s.dims.y) * size_t(nch);
    T* out = s.slab.data() + size_t(s.slabPlanes) * planeSamples;
    wavelet::lowPassPlane(a, b, s.inX, s.inY, s.produced, nch, out);
    ++s.produced;
    ++s.slabPlanes;
    if (li + 1 < ls.size()) push(ls, li + 1, out);
    if (s.slabPlanes == kUpperBrickSize.z) flush(s);
}

template <class T>
void UpperLevelWriter::Impl::flush(LevelState<T>& s) {
    if (s.slabPlanes == 0) return;
    const Vec3i bs = kUpperBrickSize;
    const int64_t gx = ceilDiv(s.dims.x, bs.x), gy = ceilDiv(s.dims.y, bs.y);
    // Packed, a row of bricks at a time: its coded bytes wait to be appended in grid order, so
    // at most a row's are held (bytesFor counts them).
    const size_t batch = size_t(packed ? gx : gx * gy);
    for (size_t first = 0; first < size_t(gx * gy); first += batch) flushCells(s, first, batch);
    s.slabZ0 += s.slabPlanes;
    s.slabPlanes = 0;
}

template <class T>
void UpperLevelWriter::Impl::flushCells(LevelState<T>& s, size_t first, size_t count) {
    const Vec3i bs = kUpperBrickSize;
    const int64_t gx = ceilDiv(s.dims.x, bs.x);
    const int64_t gz = s.slabZ0 / bs.z;
    std::vector<std::optional<UpperBrick>> made(count);
    std::vector<std::vector<std::byte>> coded(packed ? count : 0);
    pool->parallelFor(count, [&](size_t i) {
        const size_t cell = first + i;
        const Vec3i idx{int64_t(cell) % gx, int64_t(cell) / gx, gz};
        const Vec3i lo{idx.x * bs.x, idx.y * bs.y, s.slabZ0};
        const Box3i box = intersect({lo, lo + bs}, {{0, 0, 0}, s.dims});
        const Vec3i d = box.size();
        const size_t n = size_t(d.product());
        using Coef = std::conditional_t<std::is_same_v<T, uint8_t>, int16_t, int32_t>;
        std::vector<Coef> values(n * size_t(nch));  // planar channels (encodeBrick's layout)
        uint32_t mn = UINT32_MAX, mx = 0;
        size_t at = 0;
        for (int64_t z = 0; z < d.z; ++z)
            for (int64_t y = 0; y < d.y; ++y)
                for (int64_t x = 0; x < d.x; ++x, ++at) {
                    const T* v = s.slab.data() +
                                 size_t(((z * s.dims.y) + box.lo.y + y) * s.dims.x + box.lo.x + x) *
                                     size_t(nch);
                    for (int c = 0; c < nch; ++c) {
                        values[size_t(c) * n + at] = Coef(v[c]);
                        mn = std::min<uint32_t>(mn, v[c]);
                        mx = std::max<uint32_t>(mx, v[c]);
                    }
                }
        if (mx == 0) return;  // all zero: not stored, reads back as 0
        const EncodedBrick enc =
            encodeBrick(values, d, 0, manifest.sampleType, 0, zstdLevel, nch, false);
        made[i] = UpperBrick{idx, box, uint64_t(enc.bytes.size()), mn, mx};
        if (packed)
            coded[i] = std::move(enc.bytes);  // appended in grid order below
        else
            writeFileAtomic(workDir / upperBrickFileName(s.level, idx), enc.bytes);
    });
    for (size_t i = 0; i < count; ++i) {
        if (!made[i]) continue;
        if (packed) {
            if (s.fd < 0) {
                s.file = workDir / upperLevelFileName(s.level);
                s.fd = createNewFile(s.file);
            }
            writeAll(s.fd, coded[i], s.file);
            made[i]->offset = s.written;
            s.written += coded[i].size();
            coded[i] = {};
        }
        s.out.bricks.push_back(*made[i]);
    }
}

// A packed level's file gets its index and footer once its last brick is in.
template <class T>
void UpperLevelWriter::Impl::close(LevelState<T>& s) {
    summarizeUpperLevel(s.out);
    if (s.fd < 0) return;
    writeAll(s.fd, encodeUpperIndex(s.out.bricks, s.written, s.level, manifest), s.file);
    const int fd = s.fd;
    s.fd = -1;
    closeFile(fd, s.file);
}

UpperLevelWriter::Impl::~Impl() {
    std::visit(
        [](auto& ls) {
            for (auto& s : ls)
                if (s.fd >= 0) ::close(s.fd);
        },
        levels);
}

UpperLevelWriter::UpperLevelWriter(const Manifest& m, fs::path workDir, int zstdLevel,
                                   ThreadPool& pool)
    : mImpl(std::make_unique<Impl>()) {
    mImpl->manifest = m;
    mImpl->manifest.bricks.clear();
    mImpl->workDir = std::move(workDir);
    mImpl->zstdLevel = zstdLevel;
    mImpl->pool = &pool;
    mImpl->nch = m.channelCount();
    mImpl->packed = m.layout == BrickLayout::Shards;
    if (mImpl->packed) fs::create_directories(mImpl->workDir / "bricks");
    auto init = [&](auto& ls) {
        const int count = upperLevelCount(m.dims, m.levels, m.topVoxels);
        for (int i = 0; i < count; ++i) {
            auto& s = ls.emplace_back();
            s.level = m.levels + 1 + i;
            s.dims = m.levelDims(s.level);
            const Vec3i below = m.levelDims(s.level - 1);
            s.inX = below.x;
            s.inY = below.y;
            s.pending.resize(size_t(below.x * below.y) * size_t(mImpl->nch));
            // A level makes dims.z planes in all: a slab of fewer than kUpperBrickSize.z of them.
            const int64_t planes = std::min(kUpperBrickSize.z, s.dims.z);
            s.slab.resize(size_t(s.dims.x * s.dims.y * planes) * size_t(mImpl->nch));
        }
    };
    if (m.sampleType == SampleType::UInt8)
        init(mImpl->levels.emplace<0>());
    else
        init(mImpl->levels.emplace<1>());
}

UpperLevelWriter::~UpperLevelWriter() = default;

void UpperLevelWriter::addPlanes(const std::byte* planes, int64_t n) {
    std::visit(
        [&](auto& ls) {
            using T = typename std::decay_t<decltype(ls)>::value_type::Sample;
            if (ls.empty()) return;
            const T* p = reinterpret_cast<const T*>(planes);
            const size_t plane = ls[0].pending.size();
            for (int64_t z = 0; z < n; ++z) mImpl->push(ls, 0, p + size_t(z) * plane);
        },
        mImpl->levels);
}

void UpperLevelWriter::finish(Manifest& m) {
    std::visit(
        [&](auto& ls) {
            // In order: finishing a level may hand its last plane to the next one.
            for (size_t li = 0; li < ls.size(); ++li) {
                auto& s = ls[li];
                if (s.hasPending) {  // an odd last plane pairs with itself
                    s.hasPending = false;
                    mImpl->emit(ls, li, s.pending.data(), s.pending.data());
                }
                mImpl->flush(s);
                mImpl->close(s);
            }
            m.upperLevels.clear();
            for (auto& s : ls) {
                // A packed level's bricks are in its file's index, not in the manifest.
                if (mImpl->packed) s.out.bricks = {};
                m.upperLevels.push_back(std::move(s.out));
            }
        },
        mImpl->levels);
}

uint64_t UpperLevelWriter::bytesHeld() const {
    return std::visit(
        [](const auto& ls) {
            uint64_t n = 0;
            for (const auto& s : ls) n += (s.pending.size() + s.slab.size()) * sizeof(s.pending[0]);
            return n;
        },
        mImpl->levels);
}

uint64_t UpperLevelWriter::bytesFor(const Manifest& m) {
    uint64_t n = 0, row = 0;
    const int count = upperLevelCount(m.dims, m.levels, m.topVoxels);
    for (int i = 0; i < count; ++i) {
        const Vec3i dims = m.levelDims(m.levels + 1 + i), below = m.levelDims(m.levels + i);
        n += uint64_t(below.x * below.y + dims.x * dims.y * std::min(kUpperBrickSize.z, dims.z));
        // Packed: a row of bricks' coded bytes, at most what each brick can code to.
        const Box3i rowBox{
            {0, 0, 0},
            {dims.x, std::min(kUpperBrickSize.y, dims.y), std::min(kUpperBrickSize.z, dims.z)}};
        if (m.layout == BrickLayout::Shards)
            row = std::max(
                row, m.maxUpperBrickBytes(rowBox) + uint64_t(ceilDiv(dims.x, kUpperBrickSize.x)) *
                                                        65536 * uint64_t(m.channelCount()));
    }
    return n * uint64_t(m.channelCount()) * sampleBytes(m.sampleType) + row;
}

}  // namespace voxwall::store
