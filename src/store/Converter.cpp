#include "voxwall/store/Converter.h"

#include <spdlog/spdlog.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <cstdlib>

#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <future>
#include <mutex>
#include <optional>
#include <type_traits>

#include "ShardWriter.h"
#include "UpperLevels.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/Progress.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/Utf8.h"
#include "voxwall/io/Regions.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/store/StoreOutput.h"
#include "voxwall/wavelet/ColourTransform.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// Where row y of slice z of region `reg` starts, at voxel x (all in volume coordinates): a
// region's voxels are x fastest, then y, then z.
inline int64_t regionVoxel(const Box3i& reg, int64_t x, int64_t y, int64_t z) {
    const Vec3i n = reg.size();
    return ((z - reg.lo.z) * n.y + (y - reg.lo.y)) * n.x + (x - reg.lo.x);
}

// rangeTyped for N interleaved channels: each row is scanned as one flat array into K = 16 N
// running minima and maxima (lane j holds channel j mod N), a plain loop that vectorises; the
// strided per-channel loop did not (a tenth of a 3-channel convert).
template <class T, int N>
void rangeFixed(const T* src, const Box3i& reg, const Box3i& box, uint32_t* lo, uint32_t* hi) {
    constexpr int K = 16 * N;
    // uint16 as int16 with the sign bit flipped: SSE2 (the baseline) has signed 16-bit min/max
    // only (pminuw is SSE4.1), so the lanes run in int16 and are flipped back at the end.
    using S = std::conditional_t<std::is_same_v<T, uint16_t>, int16_t, T>;
    constexpr T kFlip = std::is_same_v<T, uint16_t> ? T(0x8000) : T(0);
    std::array<S, K> amn, amx;
    amn.fill(std::numeric_limits<S>::max());
    amx.fill(std::numeric_limits<S>::min());
    std::array<T, N> mn, mx;
    mn.fill(std::numeric_limits<T>::max());
    mx.fill(0);
    const int64_t len = (box.hi.x - box.lo.x) * N;
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            const T* row = src + regionVoxel(reg, box.lo.x, y, z) * N;
            int64_t i = 0;
            for (; i + K <= len; i += K)
                for (int j = 0; j < K; ++j) {
                    const S v = S(row[i + j] ^ kFlip);
                    amn[size_t(j)] = std::min(amn[size_t(j)], v);
                    amx[size_t(j)] = std::max(amx[size_t(j)], v);
                }
            for (; i < len; ++i) {  // i starts at a multiple of N: channel i mod N
                const size_t c = size_t(i % N);
                mn[c] = std::min(mn[c], row[i]);
                mx[c] = std::max(mx[c], row[i]);
            }
        }
    for (int j = 0; j < K; ++j) {
        mn[size_t(j % N)] = std::min(mn[size_t(j % N)], T(T(amn[size_t(j)]) ^ kFlip));
        mx[size_t(j % N)] = std::max(mx[size_t(j % N)], T(T(amx[size_t(j)]) ^ kFlip));
    }
    for (int c = 0; c < N; ++c) {
        lo[c] = mn[size_t(c)];
        hi[c] = mx[size_t(c)];
    }
}

// Value range of each channel of the brick's voxels inside the volume, straight from the region
// read (samples interleaved, nch per voxel): empty bricks are recognised without gathering them.
template <class T>
void rangeTyped(const std::byte* region, const Box3i& reg, const Box3i& box, int nch, uint32_t* lo,
                uint32_t* hi) {
    const T* src = reinterpret_cast<const T*>(region);
    if (nch == 1) {  // one running minimum and maximum: a reduction the compiler vectorises
        using S = std::conditional_t<std::is_same_v<T, uint16_t>, int16_t, T>;
        constexpr T kFlip = std::is_same_v<T, uint16_t> ? T(0x8000) : T(0);  // as in rangeFixed
        S mn = std::numeric_limits<S>::max(), mx = std::numeric_limits<S>::min();
        for (int64_t z = box.lo.z; z < box.hi.z; ++z)
            for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
                const T* row = src + regionVoxel(reg, box.lo.x, y, z);
                for (int64_t x = 0; x < box.hi.x - box.lo.x; ++x) {
                    const S v = S(row[x] ^ kFlip);
                    mn = std::min(mn, v);
                    mx = std::max(mx, v);
                }
            }
        lo[0] = T(T(mn) ^ kFlip);
        hi[0] = T(T(mx) ^ kFlip);
        return;
    }
    if (nch == 2) return rangeFixed<T, 2>(src, reg, box, lo, hi);
    if (nch == 3) return rangeFixed<T, 3>(src, reg, box, lo, hi);
    if (nch == 4) return rangeFixed<T, 4>(src, reg, box, lo, hi);
    std::array<T, kMaxStoreChannels> mn, mx;
    mn.fill(std::numeric_limits<T>::max());
    mx.fill(0);
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            const T* row = src + regionVoxel(reg, box.lo.x, y, z) * nch;
            for (int64_t x = 0; x < box.hi.x - box.lo.x; ++x)
                for (int c = 0; c < nch; ++c) {
                    const T v = row[x * nch + c];
                    mn[size_t(c)] = std::min(mn[size_t(c)], v);
                    mx[size_t(c)] = std::max(mx[size_t(c)], v);
                }
        }
    for (int c = 0; c < nch; ++c) {
        lo[c] = mn[size_t(c)];
        hi[c] = mx[size_t(c)];
    }
}

// One row of N interleaved channels into N planar blocks `block` values apart.
template <class T, class C, int N>
void deinterleave(const T* __restrict row, int64_t nx, C* __restrict dst, size_t block) {
    for (int64_t x = 0; x < nx; ++x)
        for (int c = 0; c < N; ++c) dst[size_t(c) * block + size_t(x)] = C(row[x * N + c]);
}

// The brick's voxels inside the volume, then edge replication out to the padded size: far edges
// are padded with their last voxel so that coarse levels there are not darkened. Channels go to
// consecutive blocks of bs.product() values (planar), colour transformed when `rct`.
template <class T, class C>
void gatherTyped(const std::byte* region, const Box3i& reg, const Box3i& box, Vec3i bs, int nch,
                 bool rct, std::vector<C>& out) {
    const Vec3i n = box.size();
    const T* src = reinterpret_cast<const T*>(region);
    const size_t block = size_t(bs.product());
    out.resize(block * size_t(nch));
    if (nch >= 2 && nch <= 4) {
        // All channels of a row in one pass (N fixed), then padding and replication per block.
        for (int64_t z = 0; z < n.z; ++z) {
            for (int64_t y = 0; y < n.y; ++y) {
                const T* row = src + regionVoxel(reg, box.lo.x, box.lo.y + y, box.lo.z + z) * nch;
                const size_t at = size_t((z * bs.y + y) * bs.x);
                if (nch == 2) deinterleave<T, C, 2>(row, n.x, out.data() + at, block);
                if (nch == 3) deinterleave<T, C, 3>(row, n.x, out.data() + at, block);
                if (nch == 4) deinterleave<T, C, 4>(row, n.x, out.data() + at, block);
            }
        }
    }
    for (int c = 0; c < nch; ++c) {
        C* blk = out.data() + size_t(c) * block;
        for (int64_t z = 0; z < bs.z; ++z) {
            for (int64_t y = 0; y < bs.y; ++y) {
                C* dst = blk + (z * bs.y + y) * bs.x;
                if (z < n.z && y < n.y) {
                    const T* row =
                        src + regionVoxel(reg, box.lo.x, box.lo.y + y, box.lo.z + z) * nch;
                    if (nch == 1)
                        for (int64_t x = 0; x < n.x; ++x) dst[x] = C(row[x]);
                    else if (nch > 4)  // 2..4: de-interleaved above
                        for (int64_t x = 0; x < n.x; ++x) dst[x] = C(row[x * nch + c]);
                    for (int64_t x = n.x; x < bs.x; ++x) dst[x] = dst[n.x - 1];
                } else {
                    const int64_t ry = std::min(y, n.y - 1), rz = std::min(z, n.z - 1);
                    std::memcpy(dst, blk + (rz * bs.y + ry) * bs.x, size_t(bs.x) * sizeof(C));
                }
            }
        }
    }
    if (rct) {
        C *r = out.data(), *g = r + block, *b = g + block;
        for (size_t i = 0; i < block; ++i) {
            C y, cb, cr;
            wavelet::rctForward(r[i], g[i], b[i], y, cb, cr);
            r[i] = y;
            g[i] = cb;
            b[i] = cr;
        }
    }
}

}  // namespace

// A slab's bytes, uninitialised, 2 MiB aligned and advised onto transparent huge pages.
class SlabBuffer {
  public:
    SlabBuffer() = default;
    void allocate(size_t bytes) {
        VOXWALL_CHECK(!mData);
        constexpr size_t kHuge = size_t{2} << 20;
        const size_t rounded = std::max(kHuge, (bytes + kHuge - 1) / kHuge * kHuge);
        mData = static_cast<std::byte*>(std::aligned_alloc(kHuge, rounded));
        if (!mData) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        ::madvise(mData, rounded, MADV_HUGEPAGE);
#endif
    }
    ~SlabBuffer() {
        std::free(mData);
    }
    SlabBuffer(const SlabBuffer&) = delete;
    SlabBuffer& operator=(const SlabBuffer&) = delete;
    std::byte* data() const {
        return mData;
    }
    void swap(SlabBuffer& o) noexcept {
        std::swap(mData, o.mData);
    }

  private:
    std::byte* mData = nullptr;
};

nlohmann::json sourceRecord(const std::string& input, const std::string& format,
                            const std::string& tool) {
    const std::time_t t = std::time(nullptr);
    char created[32];
    std::strftime(created, sizeof created, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return {{"input", input}, {"format", format}, {"tool", tool}, {"created", created}};
}

namespace {

// Where a share leaves brick layer gz's planes of level `levels` (a temporary name of a brick
// file: a failed convert's clean-up removes it with the store's own files), zero outside the
// share's shards.
fs::path planesFileName(int64_t gz, int share) {
    return fs::path("bricks") / fmt::format("p{}-{}.vxb.tmp-planes", gz, share);
}

// Options and input checked before anything is written; returns the octree depth.
int checkConvert(const io::VolumeReader& reader, const ConvertOptions& opt) {
    const io::VolumeInfo& info = reader.info();
    if (info.dims.x <= 0 || info.dims.y <= 0 || info.dims.z <= 0)
        fail<FormatError>(reader.source(), "volume has no voxels ({})", toString(info.dims));
    // What the store's manifest may not hold, it may not be given: a manifest is checked on load.
    checkDims(reader.source(), info.dims, "dims");
    for (double sp : info.spacing)
        if (!std::isfinite(sp) || !(sp > 0))
            fail<FormatError>(reader.source(),
                              "voxel spacing {}x{}x{} is not 3 finite sizes above 0",
                              info.spacing[0], info.spacing[1], info.spacing[2]);
    if (opt.levels < 0 || opt.levels > kMaxLevels)
        throw ValueError(fmt::format("`levels` must be 0..{}, got {}", kMaxLevels, opt.levels));
    const int depth = opt.depth.value_or(defaultDepth(info.dims));
    if (depth < 0 || depth > kMaxDepth)
        throw ValueError(fmt::format("`depth` must be 0..{}, got {}", kMaxDepth, depth));
    if (opt.background > sampleMax(info.sampleType))
        throw ValueError(fmt::format("`background` {} is out of range for {}", opt.background,
                                     sampleTypeName(info.sampleType)));
    if (opt.threads > 1024)
        throw ValueError(fmt::format("`threads` {} is above 1024", opt.threads));
    if (opt.zstdLevel < 1 || opt.zstdLevel > 19)
        throw ValueError(fmt::format("`zstdLevel` must be 1..19, got {}", opt.zstdLevel));
    if (opt.topVoxels < 1 || opt.topVoxels > uint64_t(kMaxVoxels))
        throw ValueError(
            fmt::format("top voxels must be 1..{}, got {}", kMaxVoxels, opt.topVoxels));
    const int nch = int(info.channelCount());
    if (nch < 1 || nch > kMaxStoreChannels)
        fail<FormatError>(reader.source(), "{} channels: a store holds 1..{}", nch,
                          kMaxStoreChannels);
    if (opt.threshold > 0 && nch > 1)
        throw ValueError(fmt::format(
            "`threshold` (lossy coding) is for single-channel input; {} has {} channels",
            reader.source().string(), nch));
    return depth;
}

// The store's channels: names made valid UTF-8 without control characters, and colours.
std::vector<StoreChannel> storeChannels(const io::VolumeReader& reader) {
    std::vector<StoreChannel> out;
    const io::VolumeInfo& info = reader.info();
    for (int c = 0; c < int(info.channelCount()); ++c) {
        const auto& ic = info.channels[size_t(c)];
        StoreChannel sc;
        // The manifest is JSON: a name must be UTF-8, cut at a character boundary.
        if (!isValidUtf8(ic.name))
            spdlog::warn("{}: channel {} name is not valid UTF-8: invalid bytes are stored as '?'",
                         reader.source().string(), c);
        sc.name = ic.name.empty() ? fmt::format("channel {}", c)
                                  : std::string(utf8Prefix(toValidUtf8(ic.name), kMaxChannelName));
        for (char& ch : sc.name)
            if ((unsigned char)ch < 0x20 || ch == 0x7f) ch = '?';
        sc.colour = {ic.colour[0], ic.colour[1], ic.colour[2]};
        out.push_back(std::move(sc));
    }
    return out;
}

// The manifest of the store to be written (no bricks yet); decides the layout.
Manifest newManifest(const io::VolumeReader& reader, const ConvertOptions& opt, int depth) {
    const io::VolumeInfo& info = reader.info();
    const int nch = int(info.channelCount());
    Manifest m;
    m.dims = info.dims;
    m.sampleType = info.sampleType;
    m.spacing = info.spacing;
    m.depth = depth;
    m.levels = opt.levels;
    m.brickSize = brickSizeFor(info.dims, depth, opt.levels);
    m.background = opt.background;
    m.topVoxels = opt.topVoxels;
    m.threshold = opt.threshold;
    m.mapping = info.mapping;
    m.source = opt.source;
    m.formatVersion = nch == 1 ? kFormatVersionSingle : kFormatVersionChannels;
    m.layout =
        opt.layout.value_or(depth >= kShardsFromDepth ? BrickLayout::Shards : BrickLayout::Files);
    m.sharded.shardDepth = std::min(depth, kShardDepth);
    using io::Interpretation;
    m.interpretation = nch == 1 ? Interpretation::Grey : info.interpretation;
    if ((m.interpretation == Interpretation::Rgb && nch != 3) ||
        (m.interpretation == Interpretation::Rgba && nch != 4))
        m.interpretation = Interpretation::Multichannel;
    m.channels = storeChannels(reader);
    // The colour transform: only for 8-bit colour, lossless; Auto decides on the first bricks.
    const bool rctEligible =
        info.sampleType == SampleType::UInt8 &&
        (m.interpretation == Interpretation::Rgb || m.interpretation == Interpretation::Rgba);
    if (opt.colourTransform == ColourTransformChoice::Rct && !rctEligible)
        throw ValueError(
            fmt::format("the colour transform is for uint8 rgb or rgba input; {} is {} {}",
                        reader.source().string(), sampleTypeName(info.sampleType),
                        io::toString(m.interpretation)));
    m.rct = rctEligible && opt.colourTransform == ColourTransformChoice::Rct;
    return m;
}

}  // namespace

// A part of a brick layer read and coded at once: bricks [g0, g1) of layer g0.z (x and y) and
// the voxels they cover inside the volume. A share's regions of a layer come row by row of
// bricks over each of its boxes of whole shards, so every shard's bricks reach it in the order
// one whole slab gives.
struct Region {
    Vec3i g0, g1;                      ///< the bricks, those of the share's shards coded
    Box3i box;                         ///< what is read
    uint64_t bytes = 0;                ///< the input of its coded bricks' boxes
    bool first = false, last = false;  ///< of its layer
};

RegionPlan planRegions(const io::VolumeReader& reader, const ConvertOptions& opt, const Manifest& m,
                       bool share) {
    const io::VolumeInfo& info = reader.info();
    const Vec3i bs = m.brickSize, d = info.dims;
    const int nch = info.channelCount();
    const uint64_t vb = info.voxelBytes(), sb = sampleBytes(info.sampleType);
    const uint64_t threads = opt.threads ? opt.threads : ThreadPool::hardwareThreads();
    RegionPlan p;
    p.budgetBytes = opt.memoryBytes;
    // What the convert holds besides its two region buffers, counted at its most.
    const uint64_t brickSamples = uint64_t(bs.product()) * uint64_t(nch);
    const uint64_t coded = brickSamples * sb + 4096;  // a coded brick's reserve (encodeBrick)
    // Per thread: the gathered brick, its wavelet bands and their scratch, the bands' byte
    // planes, zstd's output and the coded bytes (measured: 12 bytes a voxel for 8-bit bricks of
    // 4 Mi voxels), and with a threshold the original and decoded values; 4-byte coefficients
    // for 16-bit samples.
    const uint64_t coef = info.sampleType == SampleType::UInt8 ? 2 : 4;
    const uint64_t perThread = brickSamples * (coef * (opt.threshold > 0 ? 8 : 6) + 2 * sb) + coded;
    // The colour transform's trial: 8 bricks coded both ways, where it is to be decided.
    const bool trial = opt.colourTransform == ColourTransformChoice::Auto &&
                       info.sampleType == SampleType::UInt8 && (nch == 3 || nch == 4);
    const uint64_t trials = trial ? 16 * coded : 0;
    const Vec3i bsTop = ceilDiv(bs, int64_t{1} << m.levels), dimsTop = m.levelDims(m.levels);
    uint64_t upper = 0;
    if (upperLevelCount(d, m.levels, m.topVoxels) > 0) {
        upper = uint64_t(ceilDiv(d.x, bs.x) * bsTop.x * ceilDiv(d.y, bs.y) * bsTop.y * bsTop.z +
                         dimsTop.x * dimsTop.y * bsTop.z) *
                sb * uint64_t(nch);
        if (!share) upper += UpperLevelWriter::bytesFor(m);
    }
    const int64_t nbx = ceilDiv(d.x, bs.x), nby = ceilDiv(d.y, bs.y), nz = std::min(bs.z, d.z);
    const uint64_t slab = uint64_t(d.x * d.y * nz) * vb;
    const uint64_t brick = uint64_t(std::min(bs.x, d.x) * std::min(bs.y, d.y) * nz) * vb;
    // What `n` coding threads hold, with the batch of coded bricks waiting for their turn in the
    // shard (at most an eighth of the bound, at least a brick a thread).
    auto batchFor = [&](uint64_t n) -> uint64_t {
        if (m.layout != BrickLayout::Shards) return 0;
        return std::clamp<uint64_t>(p.budgetBytes / 8 / coded, n, std::max<uint64_t>(64, 16 * n));
    };
    auto fixedFor = [&](uint64_t n) {
        return kConvertBaseBytes + n * perThread + trials + upper + batchFor(n) * coded;
    };
    // Fewer threads where their scratch leaves no room for two regions of a row of bricks (many
    // small regions cost more than fewer threads), or of one brick where even a row does not fit.
    const uint64_t row = uint64_t(d.x * std::min(bs.y, d.y) * nz) * vb;
    uint64_t least = slab;
    if (reader.readsRegions())
        least = fixedFor(1) + 2 * std::min(row, slab) <= p.budgetBytes ? std::min(row, slab)
                                                                       : std::min(brick, slab);
    p.threads = unsigned(threads);
    while (p.threads > 1 && fixedFor(p.threads) + 2 * least > p.budgetBytes) --p.threads;
    p.batch = batchFor(p.threads);
    p.fixedBytes = fixedFor(p.threads);
    const uint64_t room = p.budgetBytes > p.fixedBytes ? (p.budgetBytes - p.fixedBytes) / 2 : 0;
    auto mib = [](uint64_t b) { return (b + (uint64_t{1} << 20) - 1) >> 20; };
    if (slab <= room || !reader.readsRegions()) {
        if (slab > room)
            fail<ValueError>(reader.source(),
                             "{} input cannot be read in parts, and its slabs of {} slices of "
                             "{}x{} need {} MiB: above the memory bound of {} MiB (--memory-mb)",
                             info.format, nz, d.x, d.y, mib(p.fixedBytes + 2 * slab),
                             opt.memoryBytes >> 20);
        p.rows = nby;
        p.columns = nbx;
        p.regionBytes = slab;
    } else {
        if (row <= room) {
            p.rows = std::min<int64_t>(nby, int64_t(room / row));
            p.columns = nbx;
            p.regionBytes = uint64_t(d.x * std::min(p.rows * bs.y, d.y) * nz) * vb;
        } else if (brick <= room) {
            p.rows = 1;
            p.columns = std::min<int64_t>(nbx, int64_t(room / brick));
            p.regionBytes =
                uint64_t(std::min(p.columns * bs.x, d.x) * std::min(bs.y, d.y) * nz) * vb;
        } else {
            throw ValueError(fmt::format(
                "a memory bound of {} MiB (--memory-mb) is below the {} MiB this convert needs "
                "(bricks of {}, {} threads)",
                opt.memoryBytes >> 20, mib(p.fixedBytes + 2 * brick), toString(bs), p.threads));
        }
    }
    p.regionsPerLayer = ceilDiv(nby, p.rows) * ceilDiv(nbx, p.columns);
    return p;
}

// One convert's state between its steps: the two region buffers, the pool, where bricks go
// (their own files or shards) and the levels above the bricks.
class LayerConverter {
  public:
    LayerConverter(io::VolumeReader& reader, const ConvertOptions& opt, Manifest& m,
                   fs::path workDir, ConvertShare share = {})
        : mShare(share),
          mOwn(shareShards(m, share)),
          mReader(reader),
          mInfo(reader.info()),
          mOpt(opt),
          mM(m),
          mWorkDir(std::move(workDir)),
          mNch(int(mInfo.channelCount())),
          mU8(mInfo.sampleType == SampleType::UInt8),
          mBs(m.brickSize),
          mPlan(planRegions(reader, opt, m, share.count > 1)),
          mPool(mPlan.threads) {
        const bool rctEligible = m.rct || (mU8 && (m.interpretation == io::Interpretation::Rgb ||
                                                   m.interpretation == io::Interpretation::Rgba));
        mRctDecided = !rctEligible || opt.colourTransform != ColourTransformChoice::Auto;
        if (m.layout == BrickLayout::Shards) mShards.emplace(m, mWorkDir);
        // Levels above the bricks: level `levels` of each layer (what readBox returns: its
        // bricks' coarsest low-pass, zero for empty ones) goes to the writer of the levels above.
        mBsTop = ceilDiv(mBs, int64_t{1} << opt.levels);
        mDimsTop = m.levelDims(opt.levels);
        mTopX = ceilDiv(mInfo.dims.x, mBs.x) * mBsTop.x;
        mTopY = ceilDiv(mInfo.dims.y, mBs.y) * mBsTop.y;
        mTopVoxel = sampleBytes(mInfo.sampleType) * size_t(mNch);
        mHasUpper = upperLevelCount(mInfo.dims, opt.levels, m.topVoxels) > 0;
        if (mHasUpper) {
            // A share leaves its planes to the process that makes the levels above.
            if (share.count == 1) mUpper.emplace(m, mWorkDir, opt.zstdLevel, mPool);
            mTopSlab.resize(size_t(mTopX * mTopY * mBsTop.z) * mTopVoxel);
            mTopPlanes.resize(size_t(mDimsTop.x * mDimsTop.y * mBsTop.z) * mTopVoxel);
        }
        mCurrent.allocate(mPlan.regionBytes);
        mNext.allocate(mPlan.regionBytes);
    }

    const RegionPlan& plan() const { return mPlan; }

    // Every layer of this share, region by region: the next region is read while this one's
    // bricks are encoded and stored.
    void run() {
        Progress progress("convert", mInfo.totalBytes(), mOpt.quiet);
        const int64_t layers = ceilDiv(mInfo.dims.z, mBs.z);  // beyond the volume: nothing
        std::vector<int64_t> mine;  // the brick layers with shards of this share
        for (int64_t gz = 0; gz < layers; ++gz)
            if (!mOwn.layerRun(gz).empty()) mine.push_back(gz);
        // The buffer is bound when the read is launched: the buffers swap while it runs.
        std::future<void> pending;
        uint64_t done = 0;
        std::vector<Region> regions, after;  // of this layer, of the next one
        if (!mine.empty()) {
            regions = regionsOf(mine[0]);
            pending = std::async(std::launch::async, [this, r = regions[0], buf = mCurrent.data()] {
                readRegion(r, buf);
            });
        }
        for (size_t l = 0; l < mine.size(); ++l) {
            const int64_t gz = mine[l];
            uint64_t layerBytes = 0;  // this share's part of the layer's input
            for (size_t j = 0; j < regions.size(); ++j) {
                const Region r = regions[j];
                pending.get();
                if (j + 1 == regions.size() && l + 1 < mine.size()) after = regionsOf(mine[l + 1]);
                const Region* next = j + 1 < regions.size() ? &regions[j + 1]
                                     : after.empty()        ? nullptr
                                                            : &after[0];
                if (next)
                    pending = std::async(std::launch::async, [this, n = *next, buf = mNext.data()] {
                        readRegion(n, buf);
                    });
                if (r.first && mHasUpper) std::fill(mTopSlab.begin(), mTopSlab.end(), std::byte{0});
                encodeRegion(r);
                mCurrent.swap(mNext);
                layerBytes += r.bytes;
            }
            regions = std::move(after);
            after.clear();
            if (mShards) mShards->finishLayer(gz, gz + 1 == layers);
            if (mHasUpper) addUpperPlanes(gz);
            progress.advance(layerBytes);
            done += layerBytes;  // this share's input so far (all of it for one process)
            if (mOpt.onLayer) mOpt.onLayer(done, mInfo.totalBytes());
        }
        progress.finish();
        if (mShare.count > 1) return;  // the parts are merged by finishShares
        if (mUpper) {
            mUpper->finish(mM);
            mM.formatVersion = kFormatVersionUpper;
        }
        if (mShards) mShards->finish(mM);
        std::sort(mM.bricks.begin(), mM.bricks.end(),
                  [](auto& a, auto& b) { return a.path < b.path; });
        mM.maxError = mMaxError;
    }

    /// A share's part: its shards and totals (after run).
    SharePart part() {
        SharePart p;
        auto totals = mShards->close();
        p.shards = std::move(totals.entries);
        p.levelBytes = std::move(totals.levelBytes);
        p.minValue = totals.minValue;
        p.maxValue = totals.maxValue;
        p.maxError = mMaxError;
        return p;
    }

  private:
    // A brick the colour transform's trial coded both ways, waiting for the decision.
    struct Trial {
        Vec3i index;
        std::array<uint32_t, kMaxStoreChannels> lo{}, hi{};
        std::optional<EncodedBrick> with, without;
    };

    // A box the reader knows to be background without reading it (a sparse input's region with
    // no stored data) is neither read nor scanned: it has no bricks.
    bool knownBackground(const Box3i& box) const {
        const auto v = mReader.knownValue(box);
        return v && *v <= mOpt.background;
    }
    // The regions of layer gz holding this share's shards, in grid order within each shard. The
    // share's run of the layer's shards (y, then x) is a part of a row of shards, whole rows and
    // a part of a row; each such box of bricks is read in regions of the plan's rows of bricks
    // by columns of bricks. An input that cannot be read in parts is read as the whole layer
    // (once: a stream reads forward), of which the share codes its own bricks.
    std::vector<Region> regionsOf(int64_t gz) const {
        const int64_t nbx = ceilDiv(mInfo.dims.x, mBs.x), nby = ceilDiv(mInfo.dims.y, mBs.y);
        const int64_t side = int64_t{1} << mM.shardDepth();
        const auto [a, b] = mOwn.layerRun(gz);  // not empty: a layer of this share
        std::vector<Region> regions;
        auto add = [&](Vec3i g0, Vec3i g1, Box3i box, uint64_t bytes) {
            Region r;
            r.g0 = g0;
            r.g1 = g1;
            r.box = box;
            r.bytes = bytes;
            r.first = regions.empty();
            regions.push_back(r);
        };
        auto boxOf = [&](Vec3i g0, Vec3i g1) {
            return intersect({{g0.x * mBs.x, g0.y * mBs.y, g0.z * mBs.z},
                              {g1.x * mBs.x, g1.y * mBs.y, g1.z * mBs.z}},
                             {{0, 0, 0}, mInfo.dims});
        };
        // Brick boxes (x0, y0)-(x1, y1): rows of shards sy0..sy1, shards sx0..sx1 of each.
        std::vector<std::array<int64_t, 4>> parts;
        auto part = [&](int64_t sy0, int64_t sy1, int64_t sx0, int64_t sx1) {
            parts.push_back(
                {sx0 * side, sy0 * side, std::min(nbx, sx1 * side), std::min(nby, sy1 * side)});
        };
        const int64_t n = mOwn.perRow, ya = a / n, yb = (b - 1) / n;
        if (ya == yb) {
            part(ya, ya + 1, a % n, (b - 1) % n + 1);
        } else {
            if (a % n != 0) part(ya, ya + 1, a % n, n);
            const int64_t full0 = a % n == 0 ? ya : ya + 1, full1 = b % n == 0 ? yb + 1 : yb;
            if (full0 < full1) part(full0, full1, 0, n);
            if (b % n != 0) part(yb, yb + 1, 0, b % n);
        }
        if (!mReader.readsRegions()) {
            uint64_t bytes = 0;
            for (const auto& p : parts)
                bytes += uint64_t(boxOf({p[0], p[1], gz}, {p[2], p[3], gz + 1}).volume()) *
                         mInfo.voxelBytes();
            add({0, 0, gz}, {nbx, nby, gz + 1}, boxOf({0, 0, gz}, {nbx, nby, gz + 1}), bytes);
            regions.back().last = true;
            return regions;
        }
        for (const auto& p : parts)
            for (int64_t y = p[1]; y < p[3]; y += mPlan.rows)
                for (int64_t x = p[0]; x < p[2]; x += mPlan.columns) {
                    const Vec3i g0{x, y, gz};
                    const Vec3i g1{std::min(p[2], x + mPlan.columns),
                                   std::min(p[3], y + mPlan.rows), gz + 1};
                    const Box3i box = boxOf(g0, g1);
                    add(g0, g1, box, uint64_t(box.volume()) * mInfo.voxelBytes());
                }
        regions.back().last = true;
        return regions;
    }
    void readRegion(const Region& r, std::byte* buf) {
        if (knownBackground(r.box)) return;
        // A sparse input's region (its reader knows background without reading it) of which
        // most bricks are background: only the others are read, each into its place in the
        // buffer. The rest of the buffer is never looked at (the region's bricks are cellsOf's),
        // so a huge layer around a few chunks is not filled with background.
        if (mReader.readsRegions()) {
            const std::vector<Vec3i> cells = cellsOf(r);
            const int64_t bricks = (r.g1.x - r.g0.x) * (r.g1.y - r.g0.y);
            if (int64_t(cells.size()) * 4 < bricks) return readCells(r, cells, buf);
        }
        const auto dst = std::span(buf, size_t(uint64_t(r.box.volume()) * mInfo.voxelBytes()));
        if (io::spansSlices(r.box, mInfo.dims))
            mReader.readSlices(r.box.lo.z, r.box.size().z, dst);
        else
            mReader.readRegion(r.box, dst);
    }
    void readCells(const Region& r, const std::vector<Vec3i>& cells, std::byte* buf) {
        const size_t voxel = size_t(mInfo.voxelBytes());
        const Vec3i rs = r.box.size();
        std::vector<std::byte> brick;
        for (const Vec3i& c : cells) {
            const Box3i b = mM.brickBox(c);
            const Vec3i s = b.size();
            brick.resize(size_t(b.volume()) * voxel);
            if (io::spansSlices(b, mInfo.dims))
                mReader.readSlices(b.lo.z, s.z, brick);
            else
                mReader.readRegion(b, brick);
            const size_t row = size_t(s.x) * voxel;
            for (int64_t z = 0; z < s.z; ++z)
                for (int64_t y = 0; y < s.y; ++y) {
                    const int64_t at =
                        ((b.lo.z - r.box.lo.z + z) * rs.y + (b.lo.y - r.box.lo.y + y)) * rs.x +
                        (b.lo.x - r.box.lo.x);
                    std::memcpy(buf + size_t(at) * voxel, brick.data() + size_t(z * s.y + y) * row,
                                row);
                }
        }
    }
    // The region's grid cells that may hold data, in grid order (y, then x).
    std::vector<Vec3i> cellsOf(const Region& r) const {
        std::vector<Vec3i> cells;
        if (knownBackground(r.box)) return cells;
        for (int64_t gy = r.g0.y; gy < r.g1.y; ++gy)
            for (int64_t gx = r.g0.x; gx < r.g1.x; ++gx) {
                const int sd = mM.shardDepth();
                if (!mOwn.holds({gx >> sd, gy >> sd, r.g0.z >> sd})) continue;
                const Box3i box = mM.brickBox({gx, gy, r.g0.z});
                if (!box.empty() && !knownBackground(box)) cells.push_back({gx, gy, r.g0.z});
            }
        return cells;
    }
    // Per-channel value ranges; a brick is empty only if every channel is background.
    bool ranges(const Box3i& box, uint32_t* lo, uint32_t* hi) const {
        if (mU8)
            rangeTyped<uint8_t>(mCurrent.data(), mRegion, box, mNch, lo, hi);
        else
            rangeTyped<uint16_t>(mCurrent.data(), mRegion, box, mNch, lo, hi);
        return *std::max_element(hi, hi + mNch) > mOpt.background;
    }
    EncodedBrick encode(const Box3i& box, bool rct) const {
        thread_local std::vector<int16_t> values8;
        thread_local std::vector<int32_t> values16;
        if (mU8) {
            gatherTyped<uint8_t>(mCurrent.data(), mRegion, box, mBs, mNch, rct, values8);
            return encodeBrick(values8, mBs, mOpt.levels, mInfo.sampleType, mOpt.threshold,
                               mOpt.zstdLevel, mNch, rct);
        }
        gatherTyped<uint16_t>(mCurrent.data(), mRegion, box, mBs, mNch, rct, values16);
        return encodeBrick(values16, mBs, mOpt.levels, mInfo.sampleType, mOpt.threshold,
                           mOpt.zstdLevel, mNch, rct);
    }
    // The first up to 8 non-empty bricks of a layer (in grid order: deterministic) coded both
    // ways; the transform stays if it makes them smaller. They may span regions: until 8 are
    // found or the layer ends, the region's ones wait in mTrials, coded both ways. Decided, the
    // earlier regions' ones are stored first (every brick between them is empty), this
    // region's ones go to `tried`, coded the way it chose (not coded a third time).
    void decideColourTransform(const Region& r, const std::vector<Vec3i>& cells,
                               std::vector<std::optional<EncodedBrick>>& tried) {
        const size_t earlier = mTrials.size();
        std::vector<size_t> trial;  // of cells
        for (size_t c = 0; c < cells.size() && earlier + trial.size() < 8; ++c) {
            Trial t;
            t.index = cells[c];
            if (ranges(mM.brickBox(cells[c]), t.lo.data(), t.hi.data())) {
                trial.push_back(c);
                mTrials.push_back(std::move(t));
            }
        }
        mPool.parallelFor(trial.size(), [&](size_t i) {
            Trial& t = mTrials[earlier + i];
            t.with = encode(mM.brickBox(t.index), true);
            t.without = encode(mM.brickBox(t.index), false);
        });
        if (mTrials.empty() || (mTrials.size() < 8 && !r.last)) return;
        uint64_t a = 0, b = 0;
        for (const Trial& t : mTrials) {
            a += t.with->bytes.size();
            b += t.without->bytes.size();
        }
        mM.rct = a < b;
        mRctDecided = true;
        std::vector<BrickRecord> records(earlier);
        std::vector<std::optional<EncodedBrick>> coded(earlier);
        for (size_t i = 0; i < earlier; ++i) {
            Trial& t = mTrials[i];
            coded[i] = std::move(mM.rct ? t.with : t.without);
            fillRecord(t.index, t.lo.data(), t.hi.data(), *coded[i], records[i]);
        }
        store(records, coded);
        for (size_t i = 0; i < trial.size(); ++i) {
            Trial& t = mTrials[earlier + i];
            tried[trial[i]] = std::move(mM.rct ? t.with : t.without);
        }
        mTrials.clear();
    }
    // Level `levels` of a stored brick into the layer's plane of that level.
    void decodeTop(const BrickRecord& rec, const EncodedBrick& enc) {
        std::byte* at = mTopSlab.data() +
                        size_t(rec.index.y * mBsTop.y * mTopX + rec.index.x * mBsTop.x) * mTopVoxel;
        const auto prefix =
            std::span<const std::byte>(enc.bytes).first(size_t(rec.prefixBytes.back()));
        const fs::path file = brickFilePath(mWorkDir, rec.path);
        if (mU8)
            decodeBrickSamples(prefix, enc.header, mOpt.levels, mInfo.sampleType, file,
                               reinterpret_cast<uint8_t*>(at), mTopX, mTopX * mTopY);
        else
            decodeBrickSamples(prefix, enc.header, mOpt.levels, mInfo.sampleType, file,
                               reinterpret_cast<uint16_t*>(at), mTopX, mTopX * mTopY);
    }
    // A coded brick's record (ranges lo, hi per channel); its level `levels` to the layer's plane.
    void fillRecord(Vec3i idx, const uint32_t* lo, const uint32_t* hi, const EncodedBrick& enc,
                    BrickRecord& rec) {
        rec.index = idx;
        rec.path = octantPath(idx, mM.depth);
        rec.box = mM.brickBox(idx);
        rec.minValue = *std::min_element(lo, lo + mNch);
        rec.maxValue = *std::max_element(hi, hi + mNch);
        if (mNch > 1) {
            rec.channelMin.assign(lo, lo + mNch);
            rec.channelMax.assign(hi, hi + mNch);
        }
        for (int k = 0; k <= mOpt.levels; ++k) rec.prefixBytes.push_back(enc.header.prefixBytes(k));
        if (mHasUpper) decodeTop(rec, enc);
        std::lock_guard lock(mRecordsMutex);
        mMaxError = std::max(mMaxError, enc.maxError);
    }
    // Encodes cell i of the region unless it is empty: its record, its bytes.
    std::optional<EncodedBrick> encodeCell(Vec3i idx, std::optional<EncodedBrick>& tried,
                                           BrickRecord& rec) {
        std::array<uint32_t, kMaxStoreChannels> lo{}, hi{};
        if (!ranges(mM.brickBox(idx), lo.data(), hi.data())) return std::nullopt;  // empty: reads 0
        EncodedBrick enc = tried ? std::move(*tried) : encode(mM.brickBox(idx), mM.rct);
        fillRecord(idx, lo.data(), hi.data(), enc, rec);
        return enc;
    }
    // Coded bricks in grid order: each to its own file (in parallel), or appended to its shard.
    void store(std::vector<BrickRecord>& records, std::vector<std::optional<EncodedBrick>>& coded) {
        if (mShards) {
            for (size_t i = 0; i < coded.size(); ++i)
                if (coded[i]) mShards->add(std::move(records[i]), coded[i]->bytes);
            return;
        }
        mPool.parallelFor(coded.size(), [&](size_t i) {
            if (!coded[i]) return;
            writeFileAtomic(brickFilePath(mWorkDir, records[i].path), coded[i]->bytes);
            std::lock_guard lock(mRecordsMutex);
            mM.bricks.push_back(std::move(records[i]));
        });
    }
    // The region's bricks, encoded in parallel in batches; each batch stored in grid order.
    void encodeRegion(const Region& r) {
        mRegion = r.box;
        const std::vector<Vec3i> cells = cellsOf(r);
        std::vector<std::optional<EncodedBrick>> tried(cells.size());
        if (!mRctDecided) decideColourTransform(r, cells, tried);
        if (!mRctDecided) return;  // every non-empty brick so far waits in the trial
        // A batch's coded bricks wait in memory for their turn in the shard: a batch is a few
        // bricks per thread, not the region.
        const size_t batch = mShards ? size_t(mPlan.batch) : cells.size();
        for (size_t b0 = 0; b0 < cells.size(); b0 += batch) {
            const size_t n = std::min(batch, cells.size() - b0);
            std::vector<std::optional<EncodedBrick>> coded(mShards ? n : 0);
            std::vector<BrickRecord> records(n);
            mPool.parallelFor(n, [&](size_t i) {
                auto enc = encodeCell(cells[b0 + i], tried[b0 + i], records[i]);
                if (!enc || mShards) {
                    if (mShards) coded[i] = std::move(enc);
                    return;
                }
                writeFileAtomic(brickFilePath(mWorkDir, records[i].path), enc->bytes);
                std::lock_guard lock(mRecordsMutex);
                mM.bricks.push_back(std::move(records[i]));
            });
            if (mShards) store(records, coded);
        }
    }
    // The layer's planes of level `levels`, cut to that level's dims, to the levels above (a
    // share's to its planes file).
    void addUpperPlanes(int64_t gz) {
        const int64_t zTop0 = gz * mBsTop.z;
        const int64_t nz = std::min(mBsTop.z, mDimsTop.z - zTop0);
        const size_t row = size_t(mDimsTop.x) * mTopVoxel;
        for (int64_t z = 0; z < nz; ++z)
            for (int64_t y = 0; y < mDimsTop.y; ++y)
                std::memcpy(mTopPlanes.data() + size_t(z * mDimsTop.y + y) * row,
                            mTopSlab.data() + size_t((z * mTopY + y) * mTopX) * mTopVoxel, row);
        if (mUpper)
            mUpper->addPlanes(mTopPlanes.data(), nz);
        else
            writeFileAtomic(mWorkDir / planesFileName(gz, mShare.index),
                            std::span(mTopPlanes.data(), size_t(nz * mDimsTop.y) * row));
    }

    ConvertShare mShare;
    ShareShards mOwn;
    io::VolumeReader& mReader;
    const io::VolumeInfo& mInfo;
    const ConvertOptions& mOpt;
    Manifest& mM;
    fs::path mWorkDir;
    int mNch;
    bool mU8;
    Vec3i mBs;
    RegionPlan mPlan;
    ThreadPool mPool;
    // Not zero-filled (the reader overwrites every byte) and on huge pages where the kernel
    // has them: zeroing and faulting in two slabs page by page cost a tenth of a convert.
    SlabBuffer mCurrent, mNext;
    Box3i mRegion;  // what mCurrent holds
    bool mRctDecided = true;
    std::vector<Trial> mTrials;
    std::mutex mRecordsMutex;
    uint32_t mMaxError = 0;
    std::optional<ShardWriter> mShards;
    std::optional<UpperLevelWriter> mUpper;
    bool mHasUpper = false;
    Vec3i mBsTop, mDimsTop;
    int64_t mTopX = 0, mTopY = 0;
    size_t mTopVoxel = 0;
    std::vector<std::byte> mTopSlab, mTopPlanes;
};

Manifest convertVolume(io::VolumeReader& reader, const fs::path& storeDir,
                       const ConvertOptions& opt, ConvertStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const int depth = checkConvert(reader, opt);
    Manifest m = newManifest(reader, opt, depth);
    // A convert that cannot be bounded is refused before any file is written.
    const RegionPlan plan0 = planRegions(reader, opt, m, false);
    spdlog::debug(
        "{}: memory bound {} MiB: {} region(s) a brick layer ({} row(s) of {} brick(s), {} MiB "
        "each, two held), {} MiB counted besides, {} coding thread(s)",
        reader.source().string(), opt.memoryBytes >> 20, plan0.regionsPerLayer, plan0.rows,
        plan0.columns, (plan0.regionBytes + (1 << 20) - 1) >> 20,
        (plan0.fixedBytes + (1 << 20) - 1) >> 20, plan0.threads);
    // Written into STORE.partial, locked, and moved into place at the end (StoreOutput.h).
    StoreOutput output(storeDir, opt.force);
    RegionPlan plan;
    {
        LayerConverter run(reader, opt, m, output.dir());
        plan = run.plan();
        run.run();
    }
    m.saveAtomic(output.dir());
    output.commit();
    if (stats) {
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        stats->plan = plan;
    }
    return m;
}

nlohmann::json SharePart::toJson() const {
    nlohmann::json shardsJson = nlohmann::json::array();
    for (const auto& e : shards)
        shardsJson.push_back(
            {e.cell.x, e.cell.y, e.cell.z, e.bricks, e.minValue, e.maxValue, e.fileBytes});
    return {{"shards", std::move(shardsJson)},
            {"level_bytes", levelBytes},
            {"min", minValue},
            {"max", maxValue},
            {"max_error", maxError}};
}

SharePart SharePart::fromJson(const nlohmann::json& j) {
    try {
        SharePart p;
        for (const auto& e : j.at("shards"))
            p.shards.push_back(
                {{e.at(0).get<int64_t>(), e.at(1).get<int64_t>(), e.at(2).get<int64_t>()},
                 e.at(3).get<uint32_t>(),
                 e.at(4).get<uint32_t>(),
                 e.at(5).get<uint32_t>(),
                 e.at(6).get<uint64_t>()});
        p.levelBytes = j.at("level_bytes").get<std::vector<uint64_t>>();
        p.minValue = j.at("min").get<uint32_t>();
        p.maxValue = j.at("max").get<uint32_t>();
        p.maxError = j.at("max_error").get<uint32_t>();
        return p;
    } catch (const nlohmann::json::exception& e) {
        throw InternalError(fmt::format("a convert share's part is malformed: {}", e.what()));
    }
}

ShareShards shareShards(const Manifest& m, ConvertShare share) {
    const int64_t side = int64_t{1} << m.shardDepth();
    const Vec3i shards = ceilDiv(m.volumeGrid(), side);
    const int64_t total = shards.x * shards.y * shards.z;
    ShareShards s;
    s.first = total * share.index / share.count;
    s.end = total * (share.index + 1) / share.count;
    s.perRow = shards.x;
    s.perLayer = shards.x * shards.y;
    s.shardDepth = m.shardDepth();
    return s;
}

Manifest planConvert(const io::VolumeReader& reader, const ConvertOptions& opt) {
    if (opt.colourTransform == ColourTransformChoice::Auto)
        throw ValueError(
            "colour transform auto decides on the first bricks of one process: choose rct or "
            "none for a convert in shares");
    if (opt.layout == BrickLayout::Files)
        throw ValueError("a convert in shares writes shards: layout files is for one process");
    ConvertOptions o = opt;
    o.layout = BrickLayout::Shards;
    Manifest m = newManifest(reader, o, checkConvert(reader, o));
    planRegions(reader, o, m, true);
    return m;
}

SharePart convertShare(io::VolumeReader& reader, const Manifest& m, const fs::path& workDir,
                       const ConvertOptions& opt, ConvertShare share) {
    VOXWALL_CHECK(m.layout == BrickLayout::Shards && share.count >= 1 && share.index >= 0 &&
                  share.index < share.count);
    Manifest mine = m;
    LayerConverter run(reader, opt, mine, workDir, share);
    run.run();
    return run.part();
}

void finishShares(Manifest& m, const fs::path& workDir, const ConvertOptions& opt,
                  const std::vector<SharePart>& parts, const std::function<void()>& afterLayer) {
    ShardWriter::Totals totals;
    totals.levelBytes.assign(size_t(m.levels + 1), 0);
    for (const auto& p : parts) {
        if (p.levelBytes.size() != totals.levelBytes.size())
            throw InternalError("a convert share's part has the wrong number of levels");
        totals.entries.insert(totals.entries.end(), p.shards.begin(), p.shards.end());
        for (size_t k = 0; k < p.levelBytes.size(); ++k) totals.levelBytes[k] += p.levelBytes[k];
        totals.minValue = std::min(totals.minValue, p.minValue);
        totals.maxValue = std::max(totals.maxValue, p.maxValue);
        m.maxError = std::max(m.maxError, p.maxError);
    }
    if (upperLevelCount(m.dims, m.levels, m.topVoxels) > 0) {
        // The planes of every brick layer in z order, as one process hands them over.
        ThreadPool pool(opt.threads);
        UpperLevelWriter upper(m, workDir, opt.zstdLevel, pool);
        const Vec3i bsTop = ceilDiv(m.brickSize, int64_t{1} << m.levels);
        const Vec3i dimsTop = m.levelDims(m.levels);
        const size_t voxel = sampleBytes(m.sampleType) * size_t(m.channelCount());
        const int64_t layers = ceilDiv(m.dims.z, m.brickSize.z);
        std::vector<ShareShards> shares;
        for (int i = 0; i < int(parts.size()); ++i)
            shares.push_back(shareShards(m, {i, int(parts.size())}));
        for (int64_t gz = 0; gz < layers; ++gz) {
            const int64_t nz = std::min(bsTop.z, dimsTop.z - gz * bsTop.z);
            const uint64_t want = uint64_t(nz * dimsTop.y * dimsTop.x) * voxel;
            std::vector<std::byte> planes(static_cast<size_t>(want)), share(planes.size());
            // Every share with shards in the layer left its planes, zero outside its shards.
            for (size_t i = 0; i < shares.size(); ++i) {
                if (shares[i].layerRun(gz).empty()) continue;
                const InputFile in(workDir / planesFileName(gz, int(i)));
                if (in.size() != want)
                    fail<InternalError>(in.path(), "planes file is {} bytes, the layer has {}",
                                        in.size(), want);
                in.readAt(0, share);
                for (size_t k = 0; k < planes.size(); ++k) planes[k] |= share[k];
                fs::remove(in.path());
            }
            upper.addPlanes(planes.data(), nz);
            if (afterLayer) afterLayer();
        }
        upper.finish(m);
    }
    writeShardTable(m, workDir, std::move(totals));
}

}  // namespace voxwall::store
