// voxwall extract STORE OUT --level K [--box x0,y0,z0,x1,y1,z1] [--channel K] — a subvolume at a
// level, as raw samples (x fastest) or NIfTI-1 when OUT ends in .nii. Streams one brick layer at a
// time, reading only the bricks the box touches and only their level-K prefix.
//
// Channels: a C-channel store writes every channel, raw interleaved (channel fastest, then x, y,
// z); NIfTI: RGB24 / RGBA32 for uint8 rgb / rgba stores, otherwise 5D (dim[5] = C, channel the
// slowest axis). --channel K writes channel K alone (a plain 3D volume).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <future>
#include <system_error>

#include "Command.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::app {
namespace {

namespace fs = std::filesystem;

struct ExtractCli {
    std::string store, out, box;
    int level = 0;
    int channel = -1;  ///< -1: every channel
    bool force = false;
};

enum class NiftiLayout { Scalar, Rgb24, Rgba32, Channels5d };

// A 352-byte single-file NIfTI-1 header (348 + 4-byte empty extension) for a level-k volume.
std::vector<std::byte> niftiHeader(const store::Manifest& m, Vec3i dims, int level,
                                   NiftiLayout layout) {
    std::vector<std::byte> h(352, std::byte{0});
    auto put = [&](size_t at, const auto& v) { std::memcpy(h.data() + at, &v, sizeof v); };
    put(0, int32_t{348});
    const bool c5 = layout == NiftiLayout::Channels5d;
    const int16_t dim[8] = {int16_t(c5 ? 5 : 3),
                            int16_t(dims.x),
                            int16_t(dims.y),
                            int16_t(dims.z),
                            1,
                            int16_t(c5 ? m.channelCount() : 1),
                            1,
                            1};
    put(40, dim);
    const bool u8 = m.sampleType == SampleType::UInt8;
    if (layout == NiftiLayout::Rgb24) {
        put(70, int16_t{128});  // DT_RGB24
        put(72, int16_t{24});
    } else if (layout == NiftiLayout::Rgba32) {
        put(70, int16_t{2304});  // DT_RGBA32
        put(72, int16_t{32});
    } else {
        put(70, int16_t(u8 ? 2 : 512));  // DT_UINT8 / DT_UINT16
        put(72, int16_t(u8 ? 8 : 16));
    }
    const float s = float(int64_t{1} << level);
    const float pixdim[8] = {
        1.f, float(m.spacing[0]) * s, float(m.spacing[1]) * s, float(m.spacing[2]) * s, 1, 1, 1, 1};
    put(76, pixdim);
    put(108, 352.f);                   // vox_offset
    put(112, float(m.mapping.slope));  // scl_slope: stored -> original values
    put(116, float(m.mapping.intercept));
    h[123] = std::byte{2};  // xyzt_units: mm
    put(254, int16_t{0});
    std::memcpy(h.data() + 344, "n+1\0", 4);
    return h;
}

// The partial file a signal must not leave behind: SIGINT / SIGTERM / SIGHUP delete it, then end
// the process as the signal would have (a static buffer: a handler may only unlink and raise).
char gPartialPath[4096];
volatile std::sig_atomic_t gPartialArmed = 0;

extern "C" void removePartialAndDie(int sig) {
    if (gPartialArmed) ::unlink(gPartialPath);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

void armPartialRemoval(const fs::path& tmp) {
    const std::string s = tmp.string();
    if (s.size() >= sizeof gPartialPath) return;
    std::memcpy(gPartialPath, s.c_str(), s.size() + 1);
    gPartialArmed = 1;
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, removePartialAndDie);
}

class OutputFile {
  public:
    OutputFile(fs::path path, bool force)
        : mPath(std::move(path)), mTmp(mPath.string() + ".partial") {
        std::error_code ec;
        if (fs::exists(mPath, ec) && !force)
            fail<IoError>(mPath, "already exists (use --force to replace it)");
        mFd = ::open(mTmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (mFd < 0) fail<IoError>(mPath, "cannot create: {}", std::strerror(errno));
        armPartialRemoval(mTmp);
    }
    ~OutputFile() {
        if (mFd >= 0) {
            ::close(mFd);
            ::unlink(mTmp.c_str());
        }
        gPartialArmed = 0;
    }
    /// At byte `offset` of the file (a 5D NIfTI writes each channel's part of a layer in place).
    void writeAt(uint64_t offset, std::span<const std::byte> data) {
        size_t done = 0;
        while (done < data.size()) {
            const ssize_t n =
                ::pwrite(mFd, data.data() + done, data.size() - done, off_t(offset + done));
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) fail<IoError>(mPath, "write failed: {}", std::strerror(errno));
            done += size_t(n);
        }
    }
    void write(std::span<const std::byte> data) {
        size_t done = 0;
        while (done < data.size()) {
            const ssize_t n = ::write(mFd, data.data() + done, data.size() - done);
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) fail<IoError>(mPath, "write failed: {}", std::strerror(errno));
            done += size_t(n);
        }
    }
    void commit() {
        const int fd = mFd;
        mFd = -1;
        gPartialArmed = 0;  // from here on the file is renamed into place, or removed below
        if (::close(fd) != 0 || ::rename(mTmp.c_str(), mPath.c_str()) != 0) {
            ::unlink(mTmp.c_str());
            fail<IoError>(mPath, "cannot finish writing: {}", std::strerror(errno));
        }
    }

  private:
    fs::path mPath, mTmp;
    int mFd = -1;
};

int runExtract(const ExtractCli& c) {
    store::VolumeStore store(c.store);
    const auto& m = store.manifest();
    if (c.level < 0 || c.level > m.maxLevel())
        throw ValueError(
            fmt::format("--level {}: the store has levels 0..{}", c.level, m.maxLevel()));
    Box3i box = m.volumeBox();
    if (!c.box.empty()) {
        const auto v = parseList("--box", c.box, 6);
        for (double x : v)
            if (x != std::floor(x))
                throw ValueError(fmt::format("--box: '{}' must be integers", c.box));
        box = {{int64_t(v[0]), int64_t(v[1]), int64_t(v[2])},
               {int64_t(v[3]), int64_t(v[4]), int64_t(v[5])}};
        if (box.empty() || !m.volumeBox().contains(box))
            throw ValueError(fmt::format("--box {}: must be non-empty and inside the volume {}",
                                         toString(box), toString(m.volumeBox())));
    }
    const int nch = m.channelCount();
    if (c.channel != -1 && (c.channel < 0 || c.channel >= nch))
        throw ValueError(
            fmt::format("--channel {}: {} has channels 0..{}", c.channel, c.store, nch - 1));
    const Box3i levelBox = toLevel(box, c.level);
    const bool nifti = fs::path(c.out).extension() == ".nii";
    NiftiLayout layout = NiftiLayout::Scalar;
    if (nch > 1 && c.channel < 0) {
        if (m.sampleType == SampleType::UInt8 && m.interpretation == io::Interpretation::Rgb)
            layout = NiftiLayout::Rgb24;
        else if (m.sampleType == SampleType::UInt8 && m.interpretation == io::Interpretation::Rgba)
            layout = NiftiLayout::Rgba32;
        else
            layout = NiftiLayout::Channels5d;
    }
    const bool planar = nifti && layout == NiftiLayout::Channels5d;
    const size_t sb = sampleBytes(m.sampleType);
    const uint64_t channelBytes = uint64_t(levelBox.size().product()) * sb;
    OutputFile out(c.out, c.force);
    if (nifti) out.write(niftiHeader(m, levelBox.size(), c.level, layout));
    const uint64_t dataStart = nifti ? 352 : 0;
    uint64_t written = 0;  // bytes of one channel written so far (planar)
    // A layer as it goes out: as read (all channels interleaved), one channel, or (5D NIfTI)
    // each channel at its place in the file.
    auto emit = [&](const store::LevelVolume& layer) {
        if (nch == 1 || (c.channel < 0 && !planar)) {
            out.write(layer.data);
            return;
        }
        const size_t voxels = layer.data.size() / (sb * size_t(nch));
        std::vector<std::byte> one(voxels * sb);
        for (int ch = 0; ch < nch; ++ch) {
            if (c.channel >= 0 && ch != c.channel) continue;
            for (size_t i = 0; i < voxels; ++i)
                std::memcpy(&one[i * sb], &layer.data[(i * size_t(nch) + size_t(ch)) * sb], sb);
            if (planar)
                out.writeAt(dataStart + uint64_t(ch) * channelBytes + written, one);
            else
                out.write(one);
        }
        written += voxels * sb;
    };
    store::ReadStats stats;
    // One brick layer at a time: its level-k slab follows the previous one exactly, because layer
    // boundaries are multiples of 2^k (a brick layer is a multiple of 2^levels; above the bricks
    // a layer is as many brick layers as make a multiple of 2^k). Layer i+1 is decoded (on all
    // cores) while layer i is written, so the kernel's copy into the page cache or the disk no
    // longer waits for the decoder and vice versa. Only one decode runs at a time, so `stats` needs
    // no lock; errors surface in layer order, as in a serial loop: a failed write is thrown before
    // the next layer's result is looked at, and the pending decode is waited for (its result
    // dropped) as `next` unwinds, before `out` removes the partial file.
    auto layerBox = [&](int64_t z) {
        const int64_t step = ceilDiv(m.brickSize.z, int64_t{1} << c.level) << c.level;
        const int64_t layerEnd = std::min(box.hi.z, (z / step + 1) * step);
        return Box3i{{box.lo.x, box.lo.y, z}, {box.hi.x, box.hi.y, layerEnd}};
    };
    auto decode = [&](Box3i part) { return store.readBox(c.level, part, &stats); };
    auto start = [&](Box3i part) {
        try {
            return std::async(std::launch::async, decode, part);
        } catch (const std::system_error&) {
            return std::async(std::launch::deferred, decode, part);  // no thread: decode at get()
        }
    };
    Box3i part = layerBox(box.lo.z);
    std::future<store::LevelVolume> next = start(part);
    for (;;) {
        const store::LevelVolume layer = next.get();
        const bool last = part.hi.z >= box.hi.z;
        if (!last) {
            part = layerBox(part.hi.z);
            next = start(part);
        }
        emit(layer);
        if (last) break;
    }
    out.commit();
    const std::string what =
        nch == 1 ? std::string(sampleTypeName(m.sampleType))
        : c.channel >= 0
            ? fmt::format("{}, channel {} of {}", sampleTypeName(m.sampleType), c.channel, nch)
            : fmt::format("{}, {} channels", sampleTypeName(m.sampleType), nch);
    fmt::print("{}: level {} box {} -> {} voxels ({}), {} bricks read, {} bytes read\n", c.out,
               c.level, toString(box), toString(levelBox.size()), what, stats.bricksRead,
               stats.bytesRead);
    return 0;
}

CommandRegistration reg("extract", [](CLI::App& parent) -> CommandRun {
    auto* sub =
        parent.add_subcommand("extract", "Write a subvolume at a wavelet level as raw or NIfTI");
    auto c = std::make_shared<ExtractCli>();
    sub->add_option("STORE", c->store, "Store folder")->required();
    sub->add_option("OUT", c->out, "Output file (.nii for NIfTI-1, anything else raw)")->required();
    sub->add_option("--level", c->level, "Wavelet level (0 = full resolution)")->required();
    sub->add_option("--box", c->box,
                    "x0,y0,z0,x1,y1,z1 in level-0 voxels, half-open (default: all)");
    sub->add_option("--channel", c->channel,
                    "Write only channel K (0-based; default: every channel)");
    sub->add_flag("--force", c->force, "Replace an existing OUT");
    return [c] { return runExtract(*c); };
});

}  // namespace
}  // namespace voxwall::app
