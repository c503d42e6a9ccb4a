// voxwall synth OUT --dims X,Y,Z — deterministic test volumes (raw, NIfTI-1 if OUT ends in .nii,
// NRRD if it ends in .nrrd): nested textured ellipsoids with noise on an empty background, the
// Shepp–Logan head, or an RGBA histology-like colour volume (NRRD only: raw and .nii hold one
// channel here).
// Slices are generated in parallel and written in order, so giga-scale inputs take seconds.
#include <cstring>
#include <fstream>
#include <future>

#include "Command.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/Progress.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/io/Phantom.h"

namespace voxwall::app {
namespace {

struct SynthCli {
    std::string out, dims = "256,256,113", type = "uint8", kind = "synthetic";
    uint32_t seed = 1;
    bool force = false, quiet = false;
};

int runSynth(const SynthCli& c) {
    const Vec3i dims = parseDims("--dims", c.dims, 3);
    const auto type = parseSampleType(c.type);
    if (!type) throw ValueError(fmt::format("--type: '{}' is not uint8 or uint16", c.type));
    std::unique_ptr<io::VolumeReader> gen;
    if (c.kind == "synthetic")
        gen = io::synthetic(dims, *type, c.seed);
    else if (c.kind == "shepp-logan")
        gen = io::sheppLogan3D(dims, *type);
    else if (c.kind == "histology")
        gen = io::histology(dims, c.seed);
    else
        throw ValueError(
            fmt::format("--kind: '{}' is not synthetic, shepp-logan or histology", c.kind));
    const std::filesystem::path out = c.out;
    const auto& info = gen->info();
    if (info.channelCount() > 1 && out.extension() != ".nrrd")
        throw ValueError(
            fmt::format("--kind {}: {} channels are written as NRRD only: name OUT "
                        "*.nrrd (raw and .nii hold one channel)",
                        c.kind, info.channelCount()));
    if (info.sampleType != *type) throw ValueError(fmt::format("--kind {} is uint8 only", c.kind));
    std::error_code ec;
    if (std::filesystem::exists(out, ec) && !c.force)
        fail<IoError>(out, "already exists (use --force to replace it)");
    const std::filesystem::path tmp = out.string() + ".partial";
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) fail<IoError>(out, "cannot create");
    if (out.extension() == ".nrrd") {
        const bool colour = info.channelCount() > 1;
        f << "NRRD0004\ntype: " << (*type == SampleType::UInt8 ? "uint8" : "uint16")
          << "\ndimension: " << (colour ? 4 : 3)
          << "\nsizes: " << (colour ? fmt::format("{} ", info.channelCount()) : "")
          << fmt::format("{} {} {}", dims.x, dims.y, dims.z) << "\n"
          << (colour ? "kinds: RGBA-color domain domain domain\n" : "")
          << "endian: little\nencoding: raw\n\n";
    } else if (out.extension() == ".nii") {
        char h[352] = {};
        auto put = [&](size_t at, const auto& x) { std::memcpy(h + at, &x, sizeof x); };
        put(0, int32_t{348});
        const int16_t dim[8] = {3, int16_t(dims.x), int16_t(dims.y), int16_t(dims.z), 1, 1, 1, 1};
        put(40, dim);
        put(70, int16_t(*type == SampleType::UInt8 ? 2 : 512));
        put(72, int16_t(*type == SampleType::UInt8 ? 8 : 16));
        const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
        put(76, pixdim);
        put(108, 352.f);
        std::memcpy(h + 344, "n+1\0", 4);
        f.write(h, sizeof h);
    }
    // Chunks of slices generated in parallel, written in order.
    ThreadPool pool;
    const int64_t chunk = 8;
    Progress progress("synth", info.totalBytes(), c.quiet);
    std::vector<std::byte> buf;
    for (int64_t z0 = 0; z0 < dims.z; z0 += chunk * pool.size()) {
        const int64_t z1 = std::min(dims.z, z0 + chunk * int64_t(pool.size()));
        buf.resize(size_t(z1 - z0) * info.sliceBytes());
        const size_t parts = size_t(ceilDiv(z1 - z0, chunk));
        pool.parallelFor(parts, [&](size_t p) {
            const int64_t a = z0 + int64_t(p) * chunk, b = std::min(z1, a + chunk);
            io::VolumeReader& r = *gen;  // GeneratedReader is stateless per slice
            r.readSlices(a, b - a,
                         std::span(buf.data() + size_t(a - z0) * info.sliceBytes(),
                                   size_t(b - a) * info.sliceBytes()));
        });
        f.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size()));
        if (!f) fail<IoError>(out, "write failed (disk full?)");
        progress.advance(buf.size());
    }
    f.close();
    progress.finish();
    std::filesystem::rename(tmp, out, ec);
    if (ec) fail<IoError>(out, "cannot rename into place: {}", ec.message());
    fmt::print("{}: {} {} {} volume, {:.1f} MB\n", out.string(), toString(dims),
               sampleTypeName(*type), c.kind, double(info.totalBytes()) / 1e6);
    return 0;
}

CommandRegistration reg("synth", [](CLI::App& parent) -> CommandRun {
    auto* sub =
        parent.add_subcommand("synth", "Write a deterministic synthetic volume (raw or .nii)");
    auto c = std::make_shared<SynthCli>();
    sub->add_option("OUT", c->out, "Output file (.nii for NIfTI-1, .nrrd for NRRD, otherwise raw)")
        ->required();
    sub->add_option("--dims", c->dims, "X,Y,Z (default 256,256,113, the paper's skull)");
    sub->add_option("--type", c->type, "uint8|uint16 (default uint8)");
    sub->add_option("--kind", c->kind,
                    "synthetic (nested textured ellipsoids) | shepp-logan | histology (RGBA "
                    "uint8 stained tissue, .nrrd)");
    sub->add_option("--seed", c->seed, "Noise seed (default 1)");
    sub->add_flag("--force", c->force, "Replace an existing OUT");
    sub->add_flag("--no-progress", c->quiet, "No progress output");
    return [c] { return runSynth(*c); };
});

}  // namespace
}  // namespace voxwall::app
