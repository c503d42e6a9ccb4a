// voxwall convert INPUT STORE — slices or a volume file into an octree-wavelet store.
#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>

#include "Command.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/cluster/DistributedConvert.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"
#include "voxwall/store/Converter.h"

namespace voxwall::app {
namespace {

struct ConvertCli {
    std::string input, store, format, dims, type, window, series, channels;
    std::string colourTransform = "none", layout;
    bool bigEndian = false, force = false, quiet = false;
    uint64_t headerBytes = 0;
    int depth = -1, levels = 3, volume = -1, time = -1, zstdLevel = 1;
    uint32_t background = 0, threshold = 0;
    unsigned threads = 0;
    int scaleLevel = -1;
    uint64_t memoryMb = store::kDefaultConvertMemoryMb;
};

// "K[,K...]": 1..kMaxChannels channel indices, each a non-negative integer.
std::vector<int> parseChannels(const std::string& text) {
    std::vector<int> out;
    size_t at = 0;
    while (true) {
        const size_t comma = std::min(text.find(',', at), text.size());
        int k = -1;
        const char* b = text.data() + at;
        const char* e = text.data() + comma;
        const auto r = std::from_chars(b, e, k);
        if (b == e || r.ec != std::errc() || r.ptr != e || k < 0)
            throw ValueError(fmt::format(
                "--channel: '{}' is not a list of channel numbers K[,K...] (0-based)", text));
        out.push_back(k);
        if (comma == text.size()) break;
        at = comma + 1;
    }
    if (out.size() > size_t(io::kMaxChannels))
        throw ValueError(
            fmt::format("--channel: {} channels given, at most {}", out.size(), io::kMaxChannels));
    return out;
}

void printSummary(const ConvertCli& c, const store::Manifest& m, double seconds) {
    const double mb = double(m.bytesRaw()) / 1e6;
    fmt::print(
        "{}: {} bricks of {} stored ({} empty skipped{}), depth {}, {} levels{}, {:.1f} MB -> "
        "{:.1f} MB ({:.1f}%) in {:.2f} s ({:.0f} MB/s)\n",
        c.store, m.storedBricks(), m.bricksTotal(), m.bricksTotal() - int64_t(m.storedBricks()),
        m.layout == store::BrickLayout::Shards ? fmt::format("; {} shard files", m.sharded.shards)
                                               : std::string(),
        m.depth, m.levels,
        m.upperLevels.empty() ? std::string()
                              : fmt::format(" + {} above the bricks", m.upperLevels.size()),
        mb, double(m.bytesStored()) / 1e6, 100.0 * double(m.bytesStored()) / double(m.bytesRaw()),
        seconds, mb / std::max(seconds, 1e-9));
    if (c.threshold > 0)
        fmt::print("threshold {}: maximum error {} (of {} at level 0)\n", c.threshold, m.maxError,
                   sampleMax(m.sampleType));
    else
        fmt::print("lossless: level 0 reproduces the input exactly\n");
}

int runConvert(const ConvertCli& c) {
    io::ReaderOptions ro;
    ro.format = c.format;
    if (!c.dims.empty()) {
        // X,Y,Z for a raw volume; X,Y for a folder of raw slices (z from the file count).
        const size_t n = std::count(c.dims.begin(), c.dims.end(), ',') + 1;
        ro.dims = parseDims("--dims", c.dims, n == 2 ? 2 : 3);
    }
    if (!c.type.empty()) {
        ro.type = parseSampleType(c.type);
        if (!ro.type) throw ValueError(fmt::format("--type: '{}' is not uint8 or uint16", c.type));
    }
    ro.bigEndian = c.bigEndian;
    ro.headerBytes = c.headerBytes;
    if (!c.window.empty()) {
        const auto w = parseList("--window", c.window, 2);
        if (!(w[0] < w[1]))
            throw ValueError(fmt::format("--window: LO must be below HI, got '{}'", c.window));
        ro.window = std::array<double, 2>{w[0], w[1]};
    }
    if (c.volume >= 0) ro.volume = c.volume;
    if (!c.channels.empty()) ro.channels = parseChannels(c.channels);
    if (c.time >= 0) ro.time = c.time;
    ro.series = c.series;
    if (c.scaleLevel >= 0) ro.scaleLevel = c.scaleLevel;

    auto reader = io::openVolume(c.input, ro);
    const auto& info = reader->info();
    // What the converter would refuse by value, named here by its flag.
    if (c.background > sampleMax(info.sampleType))
        throw ValueError(fmt::format("--background {} is out of range for {}", c.background,
                                     sampleTypeName(info.sampleType)));
    if (c.threshold > 0 && info.channelCount() > 1)
        throw ValueError(fmt::format(
            "--threshold (lossy coding) is for single-channel input; {} has {} channels", c.input,
            info.channelCount()));
    store::ConvertOptions opt;
    if (c.depth >= 0) opt.depth = c.depth;
    if (!c.layout.empty())
        opt.layout = c.layout == "shards" ? store::BrickLayout::Shards : store::BrickLayout::Files;
    opt.levels = c.levels;
    opt.background = c.background;
    opt.threshold = c.threshold;
    opt.threads = c.threads;
    opt.zstdLevel = c.zstdLevel;
    opt.memoryBytes = c.memoryMb << 20;
    opt.colourTransform = c.colourTransform == "rct"    ? store::ColourTransformChoice::Rct
                          : c.colourTransform == "auto" ? store::ColourTransformChoice::Auto
                                                        : store::ColourTransformChoice::None;
    opt.force = c.force;
    opt.quiet = c.quiet;
    opt.source = store::sourceRecord(std::filesystem::absolute(c.input).string(), info.format,
                                     "voxwall " VOXWALL_VERSION);
    spdlog::debug("{}: {} {} ({} format), spacing {}x{}x{}", c.input, toString(info.dims),
                  sampleTypeName(info.sampleType), info.format, info.spacing[0], info.spacing[1],
                  info.spacing[2]);
    // One process, or the ranks of `mpirun -np N` (each converts its share of the layers).
    cluster::ConvertRequest request;
    request.openInput = [&reader] { return std::move(reader); };
    request.store = c.store;
    request.options = opt;
    request.report = [&c](const store::Manifest& m, double seconds) {
        printSummary(c, m, seconds);
    };
    return cluster::runDistributedConvert(request);
}

CommandRegistration reg("convert", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand("convert",
                                      "Convert a volume (file or folder of slices) into a store");
    auto c = std::make_shared<ConvertCli>();
    sub->add_option("INPUT", c->input, "Input volume file or folder of slices")->required();
    sub->add_option("STORE", c->store, "Output store folder")->required();
    sub->add_option("--format", c->format,
                    "Force the input format (raw, nifti, nrrd, tiff, png, dicom, ...)");
    sub->add_option("--dims", c->dims, "Raw input: X,Y,Z (or X,Y for a folder of raw slices)");
    sub->add_option("--type", c->type,
                    "Raw input sample type; windowed input output type: uint8|uint16");
    sub->add_flag("--big-endian", c->bigEndian, "Raw input is big-endian");
    sub->add_option("--header-bytes", c->headerBytes, "Raw input: bytes to skip at the start");
    sub->add_option("--window", c->window,
                    "LO,HI window mapping int16/float input to the output type");
    sub->add_option("--volume", c->volume,
                    "Which volume (0-based): of a 4D NIfTI/NRRD/TIFF, or of the stacks, time "
                    "points or orientations of a DICOM series or multi-frame file");
    sub->add_option("--channel", c->channels,
                    "Multi-channel input: which channels, K[,K...] (0-based; default all)");
    sub->add_option("--time", c->time,
                    "Time series (ImageJ hyperstack, OME-TIFF): which time point (0-based)");
    sub->add_option("--series", c->series, "DICOM: series instance UID to convert");
    sub->add_option("--scale-level", c->scaleLevel,
                    "OME-Zarr: which level of the multiscale (default 0, the finest)")
        ->check(CLI::Range(0, 1000));
    sub->add_option("--depth", c->depth, "Octree depth (default: bricks of at most 64^3 voxels)")
        ->check(CLI::Range(0, store::kMaxDepth));
    sub->add_option("--layout", c->layout,
                    "Where bricks go: files (one file a brick, the paper's layout) or shards "
                    "(a cube of 16^3 bricks per file with a binary index; the default from "
                    "depth 6 on)")
        ->check(CLI::IsMember({"files", "shards"}));
    sub->add_option("--levels", c->levels, "Wavelet levels (default 3)")
        ->check(CLI::Range(0, store::kMaxLevels));
    sub->add_option("--background", c->background,
                    "Bricks with all voxels <= V are not stored (default 0)");
    sub->add_option("--threshold", c->threshold,
                    "Zero detail coefficients with |c| <= T (lossy; default 0)");
    sub->add_option("--threads", c->threads, "Worker threads, 0..1024 (default 0: all cores)")
        ->check(CLI::Range(0u, 1024u));
    sub->add_option("--colour-transform", c->colourTransform,
                    "8-bit RGB(A): none (default), rct (JPEG 2000's reversible colour transform: "
                    "~2% smaller, coarse levels within 2 of the box mean instead of 1.5), or "
                    "auto (rct where a trial on 8 bricks finds it smaller)")
        ->check(CLI::IsMember({"none", "rct", "auto"}));
    sub->add_option("--zstd-level", c->zstdLevel, "zstd level for brick chunks (default 1)")
        ->check(CLI::Range(1, 19));
    sub->add_option("--memory-mb", c->memoryMb,
                    "Memory bound in MiB (default 1024): slabs are read in regions to stay "
                    "under it; input that cannot be read in parts must fit two slabs")
        ->check(CLI::Range(uint64_t{1}, uint64_t{1} << 30));
    sub->add_flag("--force", c->force, "Replace an existing store");
    sub->add_flag("--no-progress", c->quiet, "No progress output");
    return [c] { return cluster::guardLaunch([&] { return runConvert(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
