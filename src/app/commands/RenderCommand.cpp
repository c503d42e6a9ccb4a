// voxwall render STORE [--wall W] [view options] [--out DIR] [--scale S] [--method slice|raycast]
// [--mode composite|mip|iso] [--tf NAME|FILE] [--tiles C,R ...] — render a wall's tiles to PNGs.
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "ViewOptions.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::app {
namespace {

struct RenderCli {
    std::string store;
    ViewCli view;
    std::string out = "voxwall-render";
    double scale = 1.0;
    render::RenderParams params;  // --method, --mode
    std::string tf = "gray";
    std::string window, windowLevel, background;
    double opacity = 1.0;
    std::optional<double> iso;
    double samples = 2.0;
    double opacityUnit = 1.0 / 256.0;
    bool fallback = false, nearest = false, noSkip = false, noEarly = false, noTiles = false;
    std::string fallbackBudget, textureMb;
    std::vector<std::string> tiles;
    std::string glPlatform = "auto";
    render::Renderer renderer = render::Renderer::Auto;
    unsigned loadThreads = 0;
    int repeat = 1;
    double refineMs = 250;   // cluster: --refine-ms
    std::string cameraPath;  // cluster: --camera-path
    ChannelCli channels;     // --channels, --blend, --channel-window
};

/// How the tiles are drawn: method, mode, sampling, scale, fallback, the tiles picked.
node::RenderOptions renderOptions(const RenderCli& c, const wall::Wall& wall) {
    node::RenderOptions o;
    if (!(c.scale > 0 && c.scale <= 4))
        throw ValueError(fmt::format("--scale: {} is not in (0, 4]", c.scale));
    o.scale = c.scale;
    o.params.method = c.params.method;
    o.params.mode = c.params.mode;
    o.params.interpolation =
        c.nearest ? render::Interpolation::Nearest : render::Interpolation::Linear;
    o.params.emptySpaceSkipping = !c.noSkip;
    o.params.earlyTermination = !c.noEarly;
    if (!(c.samples > 0 && c.samples <= 16))
        throw ValueError(fmt::format("--samples: {} is not in (0, 16]", c.samples));
    o.params.samplesPerVoxel = c.samples;
    if (!(c.opacityUnit > 0)) throw ValueError("--opacity-unit: must be positive");
    o.params.opacityUnit = c.opacityUnit;
    if (!c.background.empty()) {
        const auto b = parseList("--background", c.background, 3);
        for (double v : b)
            if (!(v >= 0 && v <= 1))
                throw ValueError(
                    fmt::format("--background: '{}' is not three values in [0, 1]", c.background));
        o.params.background = {float(b[0]), float(b[1]), float(b[2])};
    }
    o.fallbackOnly = c.fallback;
    o.loadThreads = c.loadThreads;
    if (c.repeat < 1 || c.repeat > 100)
        throw ValueError(fmt::format("--repeat: {} is not in 1..100", c.repeat));
    o.repeat = c.repeat;
    if (!c.fallbackBudget.empty())
        o.fallbackBudget = parseVoxelCount("--fallback-budget", c.fallbackBudget);
    for (const auto& t : c.tiles) {
        const auto v = parseList("--tiles", t, 2);
        if (v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
            throw ValueError(fmt::format("--tiles: '{}' is not COL,ROW", t));
        const int col = int(v[0]), row = int(v[1]);
        if (!wall.findTile(col, row))
            throw ValueError(fmt::format("--tiles: ({},{}) is not a tile of the {} wall ({} x {})",
                                         col, row, wall.name, wall.columns, wall.rows));
        o.tiles.emplace_back(col, row);
    }
    return o;
}

/// The TF with its window and opacity.
render::TransferFunction transferFunction(const RenderCli& c) {
    auto tf = render::TransferFunction::resolve(c.tf);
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
    return tf;
}

/// What needs the store's manifest: --texture-mb caps the plan's budget, --iso in stored values,
/// the channels shown.
void applyManifest(const RenderCli& c, const store::Manifest& manifest, node::RenderJob& job) {
    // --texture-mb: a byte budget per texture; an 8-bit texture holds twice the voxels of a
    // 16-bit one, and 4x the paper's RGBA textures (bytes count every channel's sample).
    const auto channels = resolveChannels(c.channels, job.view, manifest, c.store);
    job.channels = channels.view;
    job.channelWindows = channels.windows;
    if (!c.textureMb.empty()) {
        const double mb = parseList("--texture-mb", c.textureMb, 1)[0];
        if (!(mb > 0))
            throw ValueError(fmt::format("--texture-mb: '{}' is not a positive size", c.textureMb));
        job.options.textureBytes = uint64_t(mb * 1024 * 1024);
        const uint64_t voxels =
            job.options.textureBytes / manifest.voxelBytes();  // C samples per voxel
        if (c.view.budget.empty() || voxels < job.plan.budget) job.plan.budget = voxels;
    }
    if (c.iso) {
        const double vmax = sampleMax(manifest.sampleType);
        if (!(*c.iso >= 0 && *c.iso <= vmax))
            throw ValueError(
                fmt::format("--iso: {} is outside the stored values 0..{}", *c.iso, vmax));
        job.options.params.iso = *c.iso / vmax;
    }
}

/// One frame of the node engine (or a camera path), in this process or under mpirun: the same
/// outputs and summary either way (docs/ARCHITECTURE.md).
int runRender(const RenderCli& c) {
    node::RenderRequest request;
    auto& job = request.job;
    job.storeDir = c.store;
    job.wall = resolveWall(c.view);
    job.view = resolveView(c.view);
    job.plan = resolvePlanOptions(c.view);
    job.outDir = c.out;
    job.writeTiles = !c.noTiles;
    auto platform = render::parseGlPlatform(c.glPlatform);
    if (!platform)
        throw ValueError(fmt::format(
            "--gl-platform: '{}' is not auto, device, surfaceless or pbuffer", c.glPlatform));
    job.platform = *platform;
    job.renderer = c.renderer;
    job.options = renderOptions(c, job.wall);
    job.tf = transferFunction(c);
    applyManifest(c, store::Manifest::load(c.store), job);
    if (!(c.refineMs >= 0)) throw ValueError("--refine-ms: must be >= 0");
    request.cluster.refineMs = c.refineMs;
    request.cluster.cameraPath = c.cameraPath;
    return cluster::runDistributedRender(request);
}

CommandRegistration reg("render", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand(
        "render", "Render a wall's tiles from a store to PNG images (headless: GL or the CPU)");
    auto c = std::make_shared<RenderCli>();
    sub->add_option("STORE", c->store, "Store folder (made by voxwall convert)")->required();
    addViewOptions(sub, c->view);
    sub->add_option("--out", c->out,
                    "Output folder for tile_<col>_<row>.png, wall.png, levels.png, stats.json")
        ->capture_default_str();
    sub->add_option("--scale", c->scale, "Shrink every tile's pixels by this factor (previews)")
        ->capture_default_str();
    addMethodModeOptions(sub, c->params,
                         "slice (the paper's view-aligned texture slicing) or raycast",
                         "composite (emission-absorption), mip, or iso (shaded isosurface)");
    sub->add_option("--tf", c->tf,
                    "Transfer function: gray, ct-bone, ct-soft, mri, hot, or a ParaView .json / "
                    "ImageVis3D .1dt file")
        ->capture_default_str();
    sub->add_option(
        "--window", c->window,
        "LO,HI: stored values mapped onto the transfer function (default: the data range)");
    sub->add_option("--window-level", c->windowLevel,
                    "WIDTH,LEVEL: the same as a radiology window");
    sub->add_option("--opacity", c->opacity, "Multiply the transfer function's opacity")
        ->capture_default_str();
    sub->add_option("--opacity-unit", c->opacityUnit,
                    "Length (longest volume edge = 1) over which the TF's alpha applies")
        ->capture_default_str();
    sub->add_option(
        "--iso", c->iso,
        "Iso value for --mode iso, in stored values (default: the TF's half-opacity point)");
    sub->add_option("--samples", c->samples, "Samples per voxel edge of the rendered level")
        ->capture_default_str();
    sub->add_option("--background", c->background, "R,G,B in [0, 1] (default 0,0,0)");
    sub->add_flag("--fallback", c->fallback,
                  "Draw every tile from the resident fallback texture (the interaction view)");
    sub->add_option("--fallback-budget", c->fallbackBudget,
                    "Max voxels of the fallback texture (default 16M)");
    sub->add_option("--texture-mb", c->textureMb,
                    "Max MiB per texture (caps --budget for tiles and the fallback)");
    sub->add_option("--tiles", c->tiles, "Render only these tiles: COL,ROW ...");
    sub->add_flag("--nearest", c->nearest, "Nearest-voxel sampling instead of trilinear");
    sub->add_flag("--no-skip", c->noSkip, "Ray casting without empty-space skipping");
    sub->add_flag("--no-early-termination", c->noEarly,
                  "Ray casting without early ray termination");
    sub->add_flag("--no-tile-images", c->noTiles, "Write only wall.png, levels.png and stats.json");
    sub->add_option("--load-threads", c->loadThreads, "Threads reading bricks (0: all cores)")
        ->capture_default_str();
    sub->add_option("--repeat", c->repeat,
                    "Draw each tile N times; render_ms is the fastest (benchmarks)")
        ->capture_default_str();
    sub->add_option("--gl-platform", c->glPlatform,
                    "auto, device, surfaceless or pbuffer (also $VOXWALL_GL_PLATFORM)")
        ->capture_default_str();
    addRendererOption(sub, c->renderer);
    addChannelOptions(sub, c->channels);
    sub->add_option("--refine-ms", c->refineMs,
                    "Progressive refinement: ms between wavelet-level steps once the view is still")
        ->capture_default_str();
    sub->add_option("--camera-path", c->cameraPath,
                    "JSON list of views and interacting segments: render a numbered frame sequence "
                    "(docs/CLUSTER.md)");
    return [c] { return cluster::guardLaunch([&] { return runRender(*c); }); };
});

}  // namespace
}  // namespace voxwall::app
