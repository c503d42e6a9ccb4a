// voxwall demo — the built-in tour: a 3D Shepp–Logan phantom, converted into a store.
#include <spdlog/spdlog.h>

#include "Command.h"
#include "voxwall/io/Phantom.h"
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
    fmt::print("  {} {} voxels, octree depth {} ({} of {} bricks stored), {} wavelet levels\n", toString(m.dims),
               sampleTypeName(m.sampleType), m.depth, m.bricks.size(), m.bricksTotal(), m.levels);
    fmt::print("  {:.1f} MB raw -> {:.1f} MB stored, lossless\n", double(m.bytesRaw()) / 1e6, double(m.bytesStored()) / 1e6);
    for (int k = 0; k <= m.levels; ++k)
        fmt::print("  level {}: {} voxels, {:.2f} MB to read\n", k, toString(m.levelDims(k)), double(m.bytesForLevel(k)) / 1e6);
    fmt::print("see it with: voxwall info {}\n", storeDir.string());
    // --- render step (added by the render module) ---
    return 0;
}

CommandRegistration reg("demo", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand("demo", "Generate a phantom, convert it, and show what voxwall does");
    auto c = std::make_shared<DemoCli>();
    sub->add_option("--out", c->out, "Output folder (default voxwall-demo)");
    sub->add_option("--size", c->size, "Phantom edge in voxels (default 256)")->check(CLI::Range(8, 2048));
    return [c] { return runDemo(*c); };
});

}  // namespace
}  // namespace voxwall::app
