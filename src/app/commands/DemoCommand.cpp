// voxwall demo — the built-in tour: a 3D Shepp–Logan phantom, converted into a store.
#include <spdlog/spdlog.h>

#include "Command.h"
#include "voxwall/io/Phantom.h"
#include "voxwall/node/Job.h"
#include "voxwall/store/Converter.h"

namespace voxwall::app {
namespace {

struct DemoCli {
    std::string out = "voxwall-demo";
    int size = 256;
};

int runDemo(const DemoCli& c) {
    const std::filesystem::path out = c.out;
    const std::filesystem::path storeDir = out / "phantom.store";
    auto phantom = io::sheppLogan3D({c.size, c.size, c.size});
    store::ConvertOptions opt;
    opt.force = true;
    opt.source = {{"input", "built-in 3D Shepp-Logan phantom"}, {"format", "shepp-logan"}};
    std::filesystem::create_directories(out);
    const auto m = store::convertVolume(*phantom, storeDir, opt);
    fmt::print("demo store: {}\n", storeDir.string());
    fmt::print("  {} {} voxels, octree depth {} ({} of {} bricks stored), levels 0..{}\n",
               toString(m.dims), sampleTypeName(m.sampleType), m.depth, m.storedBricks(),
               m.bricksTotal(), m.maxLevel());
    fmt::print("  {:.1f} MB raw -> {:.1f} MB stored, lossless\n", double(m.bytesRaw()) / 1e6,
               double(m.bytesStored()) / 1e6);
    for (int k = 0; k <= m.maxLevel(); ++k)
        fmt::print("  level {}: {} voxels, {:.2f} MB to read\n", k, toString(m.levelDims(k)),
                   double(m.bytesForLevel(k)) / 1e6);
    fmt::print("see it with: voxwall info {}\n", storeDir.string());
    // --- render step (added by the render module) ---
    // The paper's wall at 1/20 of its pixels, with a per-tile budget of 1/16 of the volume so
    // that tiles showing more of it pick coarser wavelet levels (levels.png, the paper's Fig. 5b).
    node::RenderRequest request;
    auto& job = request.job;
    job.storeDir = storeDir;
    job.wall = wall::Wall::preset("hiperwall");
    job.view.rotateDeg = {0, 25, 0};
    job.plan.budget = std::max<uint64_t>(uint64_t(m.dims.product()) / 16, 4096);
    job.tf = render::TransferFunction::preset("hot");
    job.tf.setWindow(0, 100);  // the phantom's soft tissue; the skull (255) saturates
    job.tf.scaleOpacity(0.08);
    job.scale = 0.05;
    request.outputs.outDir = out / "render";
    node::runLocalRender(request);  // one frame of the node engine, its summary
    fmt::print("render it yourself: voxwall render {} --wall hiperwall --scale 0.1 --out OUT\n",
               storeDir.string());
    return 0;
}

CommandRegistration reg("demo", [](CLI::App& parent) -> CommandRun {
    auto* sub =
        parent.add_subcommand("demo", "Generate a phantom, convert it, and show what voxwall does");
    auto c = std::make_shared<DemoCli>();
    sub->add_option("--out", c->out, "Output folder (default voxwall-demo)");
    sub->add_option("--size", c->size, "Phantom edge in voxels (default 256)")
        ->check(CLI::Range(8, 2048));
    return [c] { return runDemo(*c); };
});

}  // namespace
}  // namespace voxwall::app
