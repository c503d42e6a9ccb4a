// voxwall render STORE [--wall W] [view options] [--out DIR] [--scale S] [--method slice|raycast]
// [--mode composite|mip|iso] [--tf NAME|FILE] [--tiles C,R ...] — render a wall's tiles to PNGs.
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "ViewOptions.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/core/Error.h"
#include "voxwall/node/CameraPath.h"
#include "voxwall/node/RenderBounds.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::app {
namespace {

/// render's own flags beside the shared ones (JobCli).
struct RenderCli {
    JobCli job;
    std::string out = "voxwall-render";
    double scale = 1.0;
    std::string window, windowLevel, background;
    double opacity = 1.0;
    std::optional<double> iso;
    double opacityUnit = 1.0 / 256.0;
    bool fallback = false, nearest = false, noSkip = false, noEarly = false, noTiles = false;
    std::string textureMb;
    std::vector<std::string> tiles;
    std::string glPlatform = "auto";
    unsigned loadThreads = 0;
    int repeat = 1;
    std::string cameraPath;  // cluster: --camera-path
};

constexpr double kMinTextureMb = 1.0 / 1024, kMaxTextureMb = 1 << 20;

/// How the tiles are drawn beyond the shared flags: sampling, scale, fallback, the tiles picked.
void applyRenderOptions(const RenderCli& c, node::RenderRequest& r) {
    auto& job = r.job;
    const wall::Wall& wall = job.wall;
    if (!(c.scale > 0 && c.scale <= 4))
        throw ValueError(fmt::format("--scale: {} is not in (0, 4]", c.scale));
    job.scale = c.scale;
    job.params.interpolation =
        c.nearest ? render::Interpolation::Nearest : render::Interpolation::Linear;
    job.params.emptySpaceSkipping = !c.noSkip;
    job.params.earlyTermination = !c.noEarly;
    if (!(c.opacityUnit > 0)) throw ValueError("--opacity-unit: must be positive");
    job.params.opacityUnit = c.opacityUnit;
    if (!c.background.empty()) {
        const auto b = parseList("--background", c.background, 3);
        for (double v : b)
            if (!(v >= 0 && v <= 1))
                throw ValueError(
                    fmt::format("--background: '{}' is not three values in [0, 1]", c.background));
        job.params.background = {float(b[0]), float(b[1]), float(b[2])};
    }
    job.fallbackOnly = c.fallback;
    r.node.loadThreads = c.loadThreads;
    if (c.repeat < 1 || c.repeat > 100)
        throw ValueError(fmt::format("--repeat: {} is not in 1..100", c.repeat));
    job.repeat = c.repeat;
    for (const auto& t : c.tiles) {
        const auto v = parseList("--tiles", t, 2);
        if (v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
            throw ValueError(fmt::format("--tiles: '{}' is not COL,ROW", t));
        const int col = int(v[0]), row = int(v[1]);
        if (!wall.findTile(col, row))
            throw ValueError(fmt::format("--tiles: ({},{}) is not a tile of the {} wall ({} x {})",
                                         col, row, wall.name, wall.columns, wall.rows));
        r.outputs.tiles.emplace_back(col, row);
    }
}

/// The TF with its window and opacity.
void applyTfOptions(const RenderCli& c, render::TransferFunction& tf) {
    if (!c.window.empty()) {
        const auto w = parseList("--window", c.window, 2);
        if (!(w[1] > w[0]))
            throw ValueError(fmt::format("--window: '{}' is not LO,HI with LO < HI", c.window));
        tf.setWindow(w[0], w[1]);
    }
    if (!c.windowLevel.empty()) {
        const auto w = parseList("--window-level", c.windowLevel, 2);
        if (!(w[0] > 0))
            throw ValueError(fmt::format("--window-level: '{}' is not WIDTH,LEVEL with WIDTH > 0",
                                         c.windowLevel));
        tf.setWindowLevel(w[0], w[1]);
    }
    if (!(c.opacity >= 0)) throw ValueError("--opacity: must be >= 0");
    if (c.opacity != 1.0) tf.scaleOpacity(c.opacity);
}

/// What needs the store's manifest: --texture-mb caps the plan's budget, --iso in stored values.
void applyManifest(const RenderCli& c, const store::Manifest& manifest, node::Job& job) {
    // --texture-mb: a byte budget per texture; an 8-bit texture holds twice the voxels of a
    // 16-bit one, and 4x the paper's RGBA textures (bytes count every channel's sample).
    if (!c.textureMb.empty()) {
        const double mb = parseList("--texture-mb", c.textureMb, 1)[0];
        // The option's check bounds it (1 KiB .. 1 TiB): the product cannot wrap to 0 bytes.
        if (!(mb >= kMinTextureMb && mb <= kMaxTextureMb))
            throw ValueError(fmt::format("--texture-mb: '{}' is not a size in [{}, {}] MiB",
                                         c.textureMb, kMinTextureMb, kMaxTextureMb));
        job.textureBytes = uint64_t(mb * 1024 * 1024);
        const uint64_t voxels = job.textureBytes / manifest.voxelBytes();  // C samples per voxel
        if (!c.job.view.budget || voxels < job.plan.budget) job.plan.budget = voxels;
    }
    if (c.iso) {
        const double vmax = sampleMax(manifest.sampleType);
        if (!(*c.iso >= 0 && *c.iso <= vmax))
            throw ValueError(
                fmt::format("--iso: {} is outside the stored values 0..{}", *c.iso, vmax));
        job.params.iso = *c.iso / vmax;
    }
}

/// One frame of the node engine (or a camera path), in this process or under mpirun: the same
/// outputs and summary either way (docs/ARCHITECTURE.md).
int runRender(const RenderCli& c) {
    node::RenderRequest request = resolveJob(c.job);
    auto platform = render::parseGlPlatform(c.glPlatform);
    if (!platform)
        throw ValueError(fmt::format(
            "--gl-platform: '{}' is not auto, device, surfaceless or pbuffer", c.glPlatform));
    request.node.platform = *platform;
    applyRenderOptions(c, request);
    std::string limitedBy;
    const uint64_t usable = node::usableMemory(&limitedBy);
    node::checkFrameMemory(request.job.wall, request.job.scale, request.outputs.tiles, usable,
                           limitedBy);
    applyTfOptions(c, request.job.tf);
    const store::Manifest manifest = store::Manifest::load(c.job.store);
    resolveJobChannels(c.job, manifest, request.job);
    applyManifest(c, manifest, request.job);
    request.outputs.outDir = c.out;
    request.outputs.writeTiles = !c.noTiles;
    request.outputs.cameraPath = c.cameraPath;
    // A camera path that cannot be read is its one line before any renderer starts (the loop
    // reads it again where it runs).
    if (!c.cameraPath.empty()) (void)node::CameraPath::load(c.cameraPath, request.job.view);
    return cluster::runDistributedRender(request);
}

CommandRegistration reg("render", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand(
        "render", "Render a wall's tiles from a store to PNG images (headless: GL or the CPU)");
    auto c = std::make_shared<RenderCli>();
    addJobOptions(
        sub, c->job,
        {"slice (the paper's view-aligned texture slicing) or raycast",
         "composite (emission-absorption), mip, or iso (shaded isosurface)",
         "Transfer function: gray, ct-bone, ct-soft, mri, hot, or a ParaView .json / ImageVis3D "
         ".1dt file",
         "Max voxels of the fallback texture (default 16M)",
         "Progressive refinement: ms between wavelet-level steps once the view is still"});
    sub->add_option("--out", c->out,
                    "Output folder for tile_<col>_<row>.png, wall.png, levels.png, stats.json")
        ->capture_default_str();
    sub->add_option("--scale", c->scale,
                    "Scale every tile's pixels by this factor, in (0, 4] (below 1: previews)")
        ->capture_default_str()
        ->check(numberIn(0, 4, /*aboveLo=*/true));
    sub->add_option(
        "--window", c->window,
        "LO,HI: stored values mapped onto the transfer function (default: the data range)");
    sub->add_option("--window-level", c->windowLevel,
                    "WIDTH,LEVEL: the same as a radiology window");
    sub->add_option("--opacity", c->opacity, "Multiply the transfer function's opacity")
        ->capture_default_str()
        ->check(numberIn(0, 1e6));
    sub->add_option("--opacity-unit", c->opacityUnit,
                    "Length (longest volume edge = 1) over which the TF's alpha applies")
        ->capture_default_str()
        ->check(numberIn(0, 1e6, /*aboveLo=*/true));
    sub->add_option(
           "--iso", c->iso,
           "Iso value for --mode iso, in stored values (default: the TF's half-opacity point)")
        ->check(numberIn(0, 4294967295.0));
    sub->add_option("--background", c->background, "R,G,B in [0, 1] (default 0,0,0)");
    sub->add_flag("--fallback", c->fallback,
                  "Draw every tile from the resident fallback texture (the interaction view)");
    sub->add_option("--texture-mb", c->textureMb,
                    "Max MiB per texture (caps --budget for tiles and the fallback)")
        ->check(numberIn(kMinTextureMb, kMaxTextureMb));
    sub->add_option("--tiles", c->tiles, "Render only these tiles: COL,ROW ...");
    sub->add_flag("--nearest", c->nearest, "Nearest-voxel sampling instead of trilinear");
    sub->add_flag("--no-skip", c->noSkip, "Ray casting without empty-space skipping");
    sub->add_flag("--no-early-termination", c->noEarly,
                  "Ray casting without early ray termination");
    sub->add_flag("--no-tile-images", c->noTiles, "Write only wall.png, levels.png and stats.json");
    sub->add_option("--load-threads", c->loadThreads, "Threads reading bricks (0: all cores)")
        ->capture_default_str()
        ->check(CLI::Range(0u, 1024u));
    sub->add_option("--repeat", c->repeat,
                    "Draw each tile N times; render_ms is the fastest (benchmarks)")
        ->capture_default_str()
        ->check(CLI::Range(1, 100));
    sub->add_option("--gl-platform", c->glPlatform,
                    "auto, device, surfaceless or pbuffer (also $VOXWALL_GL_PLATFORM)")
        ->capture_default_str();
    sub->add_option("--camera-path", c->cameraPath,
                    "JSON list of views and interacting segments: render a numbered frame sequence "
                    "(docs/CLUSTER.md)");
    return [c] { return cluster::guardLaunch([&] { return runRender(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
