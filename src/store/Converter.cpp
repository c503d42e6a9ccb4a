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

#include "UpperLevels.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/Progress.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/Utf8.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/store/StoreOutput.h"
#include "voxwall/wavelet/ColourTransform.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// rangeTyped for N interleaved channels: each row is scanned as one flat array into K = 16 N
// running minima and maxima (lane j holds channel j mod N), a plain loop that vectorises; the
// strided per-channel loop did not (a tenth of a 3-channel convert).
template <class T, int N>
void rangeFixed(const T* src, const io::VolumeInfo& info, const Box3i& box, int64_t slabZ0,
                uint32_t* lo, uint32_t* hi) {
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
            const T* row = src + (((z - slabZ0) * info.dims.y + y) * info.dims.x + box.lo.x) * N;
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

// Value range of each channel of the brick's voxels inside the volume, straight from the slab
// (samples interleaved, nch per voxel): empty bricks are recognised without gathering them.
template <class T>
void rangeTyped(const std::byte* slab, const io::VolumeInfo& info, const Box3i& box, int64_t slabZ0,
                int nch, uint32_t* lo, uint32_t* hi) {
    const T* src = reinterpret_cast<const T*>(slab);
    if (nch == 1) {  // one running minimum and maximum: a reduction the compiler vectorises
        using S = std::conditional_t<std::is_same_v<T, uint16_t>, int16_t, T>;
        constexpr T kFlip = std::is_same_v<T, uint16_t> ? T(0x8000) : T(0);  // as in rangeFixed
        S mn = std::numeric_limits<S>::max(), mx = std::numeric_limits<S>::min();
        for (int64_t z = box.lo.z; z < box.hi.z; ++z)
            for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
                const T* row = src + ((z - slabZ0) * info.dims.y + y) * info.dims.x;
                for (int64_t x = box.lo.x; x < box.hi.x; ++x) {
                    const S v = S(row[x] ^ kFlip);
                    mn = std::min(mn, v);
                    mx = std::max(mx, v);
                }
            }
        lo[0] = T(T(mn) ^ kFlip);
        hi[0] = T(T(mx) ^ kFlip);
        return;
    }
    if (nch == 2) return rangeFixed<T, 2>(src, info, box, slabZ0, lo, hi);
    if (nch == 3) return rangeFixed<T, 3>(src, info, box, slabZ0, lo, hi);
    if (nch == 4) return rangeFixed<T, 4>(src, info, box, slabZ0, lo, hi);
    std::array<T, kMaxStoreChannels> mn, mx;
    mn.fill(std::numeric_limits<T>::max());
    mx.fill(0);
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            const T* row = src + ((z - slabZ0) * info.dims.y + y) * info.dims.x * nch;
            for (int64_t x = box.lo.x; x < box.hi.x; ++x)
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
void gatherTyped(const std::byte* slab, const io::VolumeInfo& info, const Box3i& box,
                 int64_t slabZ0, Vec3i bs, int nch, bool rct, std::vector<C>& out) {
    const Vec3i n = box.size();
    const T* src = reinterpret_cast<const T*>(slab);
    const size_t block = size_t(bs.product());
    out.resize(block * size_t(nch));
    if (nch >= 2 && nch <= 4) {
        // All channels of a row in one pass (N fixed), then padding and replication per block.
        for (int64_t z = 0; z < n.z; ++z) {
            const int64_t sz = box.lo.z + z - slabZ0;
            for (int64_t y = 0; y < n.y; ++y) {
                const T* row =
                    src + ((sz * info.dims.y + box.lo.y + y) * info.dims.x + box.lo.x) * nch;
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
            const int64_t sz = box.lo.z + std::min(z, n.z - 1) - slabZ0;
            for (int64_t y = 0; y < bs.y; ++y) {
                C* dst = blk + (z * bs.y + y) * bs.x;
                if (z < n.z && y < n.y) {
                    const T* row =
                        src + ((sz * info.dims.y + box.lo.y + y) * info.dims.x + box.lo.x) * nch;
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
    explicit SlabBuffer(size_t bytes) {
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

Manifest convertVolume(io::VolumeReader& reader, const fs::path& storeDir,
                       const ConvertOptions& opt, ConvertStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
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
        throw ValueError(fmt::format("--levels must be 0..{}, got {}", kMaxLevels, opt.levels));
    const int depth = opt.depth.value_or(defaultDepth(info.dims));
    if (depth < 0 || depth > kMaxDepth)
        throw ValueError(fmt::format("--depth must be 0..{}, got {}", kMaxDepth, depth));
    if (opt.background > sampleMax(info.sampleType))
        throw ValueError(fmt::format("--background {} is out of range for {}", opt.background,
                                     sampleTypeName(info.sampleType)));
    if (opt.threads > 1024) throw ValueError(fmt::format("threads: {} is above 1024", opt.threads));
    if (opt.zstdLevel < 1 || opt.zstdLevel > 19) throw ValueError("--zstd-level must be 1..19");
    const int nch = int(info.channelCount());
    if (nch < 1 || nch > kMaxStoreChannels)
        fail<FormatError>(reader.source(), "{} channels: a store holds 1..{}", nch,
                          kMaxStoreChannels);
    if (opt.threshold > 0 && nch > 1)
        throw ValueError(fmt::format(
            "--threshold (lossy coding) is for single-channel input; {} has {} channels",
            reader.source().string(), nch));

    Manifest m;
    m.dims = info.dims;
    m.sampleType = info.sampleType;
    m.spacing = info.spacing;
    m.depth = depth;
    m.levels = opt.levels;
    m.brickSize = brickSizeFor(info.dims, depth, opt.levels);
    m.background = opt.background;
    if (opt.topVoxels < 1 || opt.topVoxels > uint64_t(kMaxVoxels))
        throw ValueError(
            fmt::format("top voxels must be 1..{}, got {}", kMaxVoxels, opt.topVoxels));
    m.topVoxels = opt.topVoxels;
    m.threshold = opt.threshold;
    m.mapping = info.mapping;
    m.source = opt.source;
    m.formatVersion = nch == 1 ? kFormatVersionSingle : kFormatVersionChannels;
    using io::Interpretation;
    m.interpretation = nch == 1 ? Interpretation::Grey : info.interpretation;
    if ((m.interpretation == Interpretation::Rgb && nch != 3) ||
        (m.interpretation == Interpretation::Rgba && nch != 4))
        m.interpretation = Interpretation::Multichannel;
    m.channels.clear();
    for (int c = 0; c < nch; ++c) {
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
        m.channels.push_back(std::move(sc));
    }
    // The colour transform: only for 8-bit colour, lossless; Auto decides on the first bricks.
    const bool rctEligible =
        info.sampleType == SampleType::UInt8 &&
        (m.interpretation == Interpretation::Rgb || m.interpretation == Interpretation::Rgba);
    if (opt.colourTransform == ColourTransformChoice::Rct && !rctEligible)
        throw ValueError(
            fmt::format("the colour transform is for uint8 rgb or rgba input; {} is "
                        "{} {}",
                        reader.source().string(), sampleTypeName(info.sampleType),
                        io::toString(m.interpretation)));
    bool rctDecided = !rctEligible || opt.colourTransform != ColourTransformChoice::Auto;
    m.rct = rctEligible && opt.colourTransform == ColourTransformChoice::Rct;

    // Written into STORE.partial, locked, and moved into place at the end (StoreOutput.h).
    StoreOutput output(storeDir, opt.force);
    const fs::path workDir = output.dir();
    {
        const int64_t grid = m.gridSize();
        const Vec3i bs = m.brickSize;
        const uint64_t slabCap = uint64_t(bs.z) * info.sliceBytes();
        ThreadPool pool(opt.threads);
        Progress progress("convert", info.totalBytes(), opt.quiet);
        std::mutex recordsMutex;
        uint32_t maxError = 0;

        // Not zero-filled (the reader overwrites every byte) and on huge pages where the kernel
        // has them: zeroing and faulting in two slabs page by page cost a tenth of a convert.
        SlabBuffer current(slabCap), next(slabCap);
        // Levels above the bricks: level `levels` of each layer (what readBox returns: its
        // bricks' coarsest low-pass, zero for empty ones) goes to the writer of the levels above.
        std::optional<UpperLevelWriter> upper;
        const Vec3i bsTop = ceilDiv(bs, int64_t{1} << opt.levels);
        const Vec3i dimsTop = m.levelDims(opt.levels);
        const int64_t topX = ceilDiv(info.dims.x, bs.x) * bsTop.x;
        const int64_t topY = ceilDiv(info.dims.y, bs.y) * bsTop.y;
        const size_t topVoxel = sampleBytes(info.sampleType) * size_t(nch);
        std::vector<std::byte> topSlab, topPlanes;
        if (upperLevelCount(info.dims, opt.levels, m.topVoxels) > 0) {
            upper.emplace(m, workDir, opt.zstdLevel, pool);
            topSlab.resize(size_t(topX * topY * bsTop.z) * topVoxel);
            topPlanes.resize(size_t(dimsTop.x * dimsTop.y * bsTop.z) * topVoxel);
        }
        // A layer of bricks the reader knows to be background without reading it (a sparse
        // input's region with no stored data) is neither read nor scanned: it has no bricks.
        auto knownBackground = [&](const Box3i& box) {
            const auto v = reader.knownValue(box);
            return v && *v <= opt.background;
        };
        auto layerBox = [&](int64_t gz) {
            return Box3i{{0, 0, gz * bs.z},
                         {info.dims.x, info.dims.y, std::min((gz + 1) * bs.z, info.dims.z)}};
        };
        // The buffer is bound when the read is launched: the vectors swap while it runs.
        auto readSlab = [&](int64_t gz, std::byte* buf) {
            const int64_t z0 = gz * bs.z, z1 = std::min(z0 + bs.z, info.dims.z);
            if (knownBackground(layerBox(gz))) return;
            reader.readSlices(z0, z1 - z0, std::span(buf, size_t(z1 - z0) * info.sliceBytes()));
        };
        const int64_t layers = ceilDiv(info.dims.z, bs.z);  // layers beyond the volume hold nothing
        std::future<void> pending = std::async(std::launch::async, readSlab, 0, current.data());
        for (int64_t gz = 0; gz < layers; ++gz) {
            pending.get();
            if (gz + 1 < layers)
                pending = std::async(std::launch::async, readSlab, gz + 1, next.data());
            const int64_t slabZ0 = gz * bs.z;
            std::vector<Vec3i> cells;
            if (!knownBackground(layerBox(gz)))
                for (int64_t gy = 0; gy < grid; ++gy)
                    for (int64_t gx = 0; gx < grid; ++gx) {
                        const Box3i box = m.brickBox({gx, gy, gz});
                        if (!box.empty() && !knownBackground(box)) cells.push_back({gx, gy, gz});
                    }
            const bool u8 = info.sampleType == SampleType::UInt8;
            // Per-channel value ranges; a brick is empty only if every channel is background.
            auto ranges = [&](const Box3i& box, uint32_t* lo, uint32_t* hi) {
                if (u8)
                    rangeTyped<uint8_t>(current.data(), info, box, slabZ0, nch, lo, hi);
                else
                    rangeTyped<uint16_t>(current.data(), info, box, slabZ0, nch, lo, hi);
                return *std::max_element(hi, hi + nch) > opt.background;
            };
            auto encode = [&](const Box3i& box, bool rct) {
                thread_local std::vector<int16_t> values8;
                thread_local std::vector<int32_t> values16;
                if (u8) {
                    gatherTyped<uint8_t>(current.data(), info, box, slabZ0, bs, nch, rct, values8);
                    return encodeBrick(values8, bs, opt.levels, info.sampleType, opt.threshold,
                                       opt.zstdLevel, nch, rct);
                }
                gatherTyped<uint16_t>(current.data(), info, box, slabZ0, bs, nch, rct, values16);
                return encodeBrick(values16, bs, opt.levels, info.sampleType, opt.threshold,
                                   opt.zstdLevel, nch, rct);
            };
            // The trial's bricks, coded the way it chose: not coded a third time below.
            std::vector<std::optional<EncodedBrick>> tried(cells.size());
            if (upper) std::fill(topSlab.begin(), topSlab.end(), std::byte{0});
            if (!rctDecided) {
                // The first up to 8 non-empty bricks (in grid order: deterministic) coded both
                // ways; the transform stays if it makes them smaller.
                std::vector<size_t> trial;
                std::array<uint32_t, kMaxStoreChannels> lo{}, hi{};
                for (size_t c = 0; c < cells.size() && trial.size() < 8; ++c)
                    if (ranges(m.brickBox(cells[c]), lo.data(), hi.data())) trial.push_back(c);
                if (!trial.empty()) {
                    std::vector<std::optional<EncodedBrick>> with(trial.size()),
                        without(trial.size());
                    pool.parallelFor(trial.size(), [&](size_t i) {
                        with[i] = encode(m.brickBox(cells[trial[i]]), true);
                        without[i] = encode(m.brickBox(cells[trial[i]]), false);
                    });
                    uint64_t a = 0, b = 0;
                    for (size_t i = 0; i < trial.size(); ++i) {
                        a += with[i]->bytes.size();
                        b += without[i]->bytes.size();
                    }
                    m.rct = a < b;
                    rctDecided = true;
                    for (size_t i = 0; i < trial.size(); ++i)
                        tried[trial[i]] = std::move(m.rct ? with[i] : without[i]);
                }
            }
            pool.parallelFor(cells.size(), [&](size_t i) {
                const Vec3i idx = cells[i];
                const Box3i box = m.brickBox(idx);
                std::array<uint32_t, kMaxStoreChannels> lo{}, hi{};
                if (!ranges(box, lo.data(), hi.data()))
                    return;  // empty: not stored, reads back as 0
                const EncodedBrick enc = tried[i] ? std::move(*tried[i]) : encode(box, m.rct);
                BrickRecord rec;
                rec.index = idx;
                rec.path = octantPath(idx, depth);
                rec.box = box;
                rec.minValue = *std::min_element(lo.begin(), lo.begin() + nch);
                rec.maxValue = *std::max_element(hi.begin(), hi.begin() + nch);
                if (nch > 1) {
                    rec.channelMin.assign(lo.begin(), lo.begin() + nch);
                    rec.channelMax.assign(hi.begin(), hi.begin() + nch);
                }
                for (int k = 0; k <= opt.levels; ++k)
                    rec.prefixBytes.push_back(enc.header.prefixBytes(k));
                writeFileAtomic(brickFilePath(workDir, rec.path), enc.bytes);
                if (upper) {
                    std::byte* at = topSlab.data() +
                                    size_t(idx.y * bsTop.y * topX + idx.x * bsTop.x) * topVoxel;
                    const auto prefix = std::span<const std::byte>(enc.bytes).first(
                        size_t(enc.header.prefixBytes(opt.levels)));
                    const fs::path file = brickFilePath(workDir, rec.path);
                    if (u8)
                        decodeBrickSamples(prefix, enc.header, opt.levels, info.sampleType, file,
                                           reinterpret_cast<uint8_t*>(at), topX, topX * topY);
                    else
                        decodeBrickSamples(prefix, enc.header, opt.levels, info.sampleType, file,
                                           reinterpret_cast<uint16_t*>(at), topX, topX * topY);
                }
                std::lock_guard lock(recordsMutex);
                maxError = std::max(maxError, enc.maxError);
                m.bricks.push_back(std::move(rec));
            });
            if (upper) {
                // The layer's planes of level `levels`, cut to that level's dims.
                const int64_t zTop0 = gz * bsTop.z;
                const int64_t nz = std::min(bsTop.z, dimsTop.z - zTop0);
                const size_t row = size_t(dimsTop.x) * topVoxel;
                for (int64_t z = 0; z < nz; ++z)
                    for (int64_t y = 0; y < dimsTop.y; ++y)
                        std::memcpy(topPlanes.data() + size_t(z * dimsTop.y + y) * row,
                                    topSlab.data() + size_t((z * topY + y) * topX) * topVoxel, row);
                upper->addPlanes(topPlanes.data(), nz);
            }
            current.swap(next);
            const int64_t z1 = std::min(slabZ0 + bs.z, info.dims.z);
            progress.advance(uint64_t(z1 - slabZ0) * info.sliceBytes());
            if (opt.onLayer) opt.onLayer(uint64_t(z1) * info.sliceBytes(), info.totalBytes());
        }
        progress.finish();
        if (upper) {
            upper->finish(m);
            m.formatVersion = kFormatVersionUpper;
        }
        std::sort(m.bricks.begin(), m.bricks.end(),
                  [](auto& a, auto& b) { return a.path < b.path; });
        m.maxError = maxError;
        m.saveAtomic(workDir);
        output.commit();
        if (stats) {
            stats->seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            stats->slabBytes = slabCap;
        }
    }
    return m;
}

}  // namespace voxwall::store
