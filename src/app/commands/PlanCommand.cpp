// voxwall plan STORE [--wall W] [--view V | --rotate ... --zoom ... --pan ...] [--budget N]
// [--lod budget|screen] [--json] — what each tile of the wall would load (paper 6.1).
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "ViewOptions.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/view/PlanJson.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::app {
namespace {

struct PlanCli {
    std::string store;
    ViewCli view;
    bool json = false;
};

std::string humanBytes(uint64_t b) {
    if (b >= (uint64_t{1} << 30))
        return fmt::format("{:.2f} GiB", double(b) / double(uint64_t{1} << 30));
    if (b >= (uint64_t{1} << 20))
        return fmt::format("{:.1f} MiB", double(b) / double(uint64_t{1} << 20));
    if (b >= 1024) return fmt::format("{:.1f} KiB", double(b) / 1024);
    return fmt::format("{} B", b);
}

int runPlan(const PlanCli& c) {
    const wall::Wall w = resolveWall(c.view);
    const view::ViewParams v = resolveView(c.view);
    const view::PlanOptions opts = resolvePlanOptions(c.view);
    const auto dir = store::openStoreDir(c.store);
    const store::Manifest m = store::Manifest::load(*dir);
    const store::BrickIndex index(m, dir);  // a sharded store's shards are read where tiles show
    const view::WallPlan plan = view::planWall(index, w, v, opts);
    if (c.json) {
        fmt::print("{}\n", view::planJson(c.store, m, w, v, plan).dump(2));
        return 0;
    }
    fmt::print("store   {}: {}, depth {}, levels 0..{}, {} bricks stored\n", c.store,
               toString(m.dims), m.depth, m.maxLevel(), m.storedBricks());
    fmt::print("wall    {}: {} x {} tiles of {} x {} px\n", w.name, w.columns, w.rows,
               w.tileWidthPx, w.tileHeightPx);
    fmt::print("view    {}, zoom {}, rotate {},{},{}, pan {},{}\n",
               view::projectionName(v.projection), v.zoom, v.rotateDeg.x, v.rotateDeg.y,
               v.rotateDeg.z, v.pan.x, v.pan.y);
    fmt::print("budget  {} voxels per tile, lod {}\n\n", plan.budget, plan.lod);
    fmt::print("{:>9} {:>4} {:>5} {:>6} {:>6}  {:<40} {:>12} {:>11} {:>6}\n", "tile", "node",
               "level", "budget", "screen", "box (level-0 voxels, half-open)", "voxels", "bytes",
               "bricks");
    uint64_t bytes = 0;
    for (const auto& t : plan.tiles) {
        const std::string tile = fmt::format("({},{})", t.col, t.row);
        if (!t.box) {
            fmt::print("{:>9} {:>4} {:>5} {:>6} {:>6}  {:<40} {:>12} {:>11} {:>6}\n", tile, t.node,
                       "-", "-", "-", "(no data)", 0, 0, 0);
            continue;
        }
        fmt::print("{:>9} {:>4} {:>5} {:>6} {:>6}  {:<40} {:>12} {:>11} {:>6}{}\n", tile, t.node,
                   *t.level, *t.budgetLevel, *t.screenLevel, toString(*t.box), t.voxels, t.bytes,
                   t.bricks, t.overBudget ? "  over budget" : "");
        bytes += t.bytes;
    }
    fmt::print("\n");
    if (plan.tilesWithData == 0) {
        fmt::print("no tile shows any data\n");
    } else {
        fmt::print(
            "average level {:.3f} over {} of {} tiles; {:.2f}% of the original voxels shown; {} to "
            "read\n",
            plan.averageLevel, plan.tilesWithData, plan.tiles.size(), plan.percentVoxels,
            humanBytes(bytes));
    }
    return 0;
}

CommandRegistration reg("plan", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand(
        "plan", "Per tile of a wall: subvolume, wavelet level, voxels and bytes to load");
    auto c = std::make_shared<PlanCli>();
    sub->add_option("STORE", c->store, "Store folder (made by voxwall convert)")->required();
    addViewOptions(sub, c->view);
    sub->add_flag("--json", c->json, "Print the plan as JSON");
    return [c] { return runPlan(*c); };
});

}  // namespace
}  // namespace voxwall::app
