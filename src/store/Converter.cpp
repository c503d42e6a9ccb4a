#include "voxwall/store/Converter.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <mutex>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/Progress.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/store/StoreOutput.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// Value range of the brick's voxels inside the volume, straight from the slab: empty bricks are
// recognised without gathering them.
template <class T>
void rangeTyped(const std::byte* slab, const io::VolumeInfo& info, const Box3i& box, int64_t slabZ0,
                uint32_t& lo, uint32_t& hi) {
    const T* src = reinterpret_cast<const T*>(slab);
    T mn = std::numeric_limits<T>::max(), mx = 0;
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        for (int64_t y = box.lo.y; y < box.hi.y; ++y) {
            const T* row = src + ((z - slabZ0) * info.dims.y + y) * info.dims.x;
            for (int64_t x = box.lo.x; x < box.hi.x; ++x) {
                mn = std::min(mn, row[x]);
                mx = std::max(mx, row[x]);
            }
        }
    lo = mn;
    hi = mx;
}

template <class T, class C>
void gatherTyped(const std::byte* slab, const io::VolumeInfo& info, const Box3i& box,
                 int64_t slabZ0, Vec3i bs, std::vector<C>& out) {
    // The brick's voxels inside the volume, then edge replication out to the padded size: far
    // edges are padded with their last voxel so that coarse levels there are not darkened.
    const Vec3i n = box.size();
    const T* src = reinterpret_cast<const T*>(slab);
    out.resize(size_t(bs.product()));
    for (int64_t z = 0; z < bs.z; ++z) {
        const int64_t sz = box.lo.z + std::min(z, n.z - 1) - slabZ0;
        for (int64_t y = 0; y < bs.y; ++y) {
            C* dst = out.data() + (z * bs.y + y) * bs.x;
            if (z < n.z && y < n.y) {
                const T* row = src + (sz * info.dims.y + box.lo.y + y) * info.dims.x + box.lo.x;
                for (int64_t x = 0; x < n.x; ++x) dst[x] = C(row[x]);
                for (int64_t x = n.x; x < bs.x; ++x) dst[x] = dst[n.x - 1];
            } else {
                const int64_t ry = std::min(y, n.y - 1), rz = std::min(z, n.z - 1);
                std::memcpy(dst, out.data() + (rz * bs.y + ry) * bs.x, size_t(bs.x) * sizeof(C));
            }
        }
    }
}

}  // namespace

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
    if (info.channelCount() != 1)  // until the store holds channels (issue 14)
        fail<FormatError>(reader.source(),
                          "{} channels: the store holds one, choose it with --channel K",
                          info.channelCount());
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

    Manifest m;
    m.dims = info.dims;
    m.sampleType = info.sampleType;
    m.spacing = info.spacing;
    m.depth = depth;
    m.levels = opt.levels;
    m.brickSize = brickSizeFor(info.dims, depth, opt.levels);
    m.background = opt.background;
    m.threshold = opt.threshold;
    m.mapping = info.mapping;
    m.source = opt.source;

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

        std::vector<std::byte> current(slabCap), next(slabCap);
        // The buffer is bound when the read is launched: the vectors swap while it runs.
        auto readSlab = [&](int64_t gz, std::byte* buf) {
            const int64_t z0 = gz * bs.z, z1 = std::min(z0 + bs.z, info.dims.z);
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
            for (int64_t gy = 0; gy < grid; ++gy)
                for (int64_t gx = 0; gx < grid; ++gx)
                    if (!m.brickBox({gx, gy, gz}).empty()) cells.push_back({gx, gy, gz});
            pool.parallelFor(cells.size(), [&](size_t i) {
                const Vec3i idx = cells[i];
                const Box3i box = m.brickBox(idx);
                thread_local std::vector<int16_t> values8;
                thread_local std::vector<int32_t> values16;
                const bool u8 = info.sampleType == SampleType::UInt8;
                uint32_t lo = 0, hi = 0;
                if (u8)
                    rangeTyped<uint8_t>(current.data(), info, box, slabZ0, lo, hi);
                else
                    rangeTyped<uint16_t>(current.data(), info, box, slabZ0, lo, hi);
                if (hi <= opt.background) return;  // empty: not stored, reads back as 0
                EncodedBrick enc;
                if (u8) {
                    gatherTyped<uint8_t>(current.data(), info, box, slabZ0, bs, values8);
                    enc = encodeBrick(values8, bs, opt.levels, info.sampleType, opt.threshold,
                                      opt.zstdLevel);
                } else {
                    gatherTyped<uint16_t>(current.data(), info, box, slabZ0, bs, values16);
                    enc = encodeBrick(values16, bs, opt.levels, info.sampleType, opt.threshold,
                                      opt.zstdLevel);
                }
                BrickRecord rec;
                rec.index = idx;
                rec.path = octantPath(idx, depth);
                rec.box = box;
                rec.minValue = lo;
                rec.maxValue = hi;
                for (int k = 0; k <= opt.levels; ++k)
                    rec.prefixBytes.push_back(enc.header.prefixBytes(k));
                writeFileAtomic(brickFilePath(workDir, rec.path), enc.bytes);
                std::lock_guard lock(recordsMutex);
                maxError = std::max(maxError, enc.maxError);
                m.bricks.push_back(std::move(rec));
            });
            current.swap(next);
            const int64_t z1 = std::min(slabZ0 + bs.z, info.dims.z);
            progress.advance(uint64_t(z1 - slabZ0) * info.sliceBytes());
        }
        progress.finish();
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
