// voxwall wall PRESET|FILE [--json] — print and validate a wall description.
#include <memory>

#include <fmt/format.h>

#include "Command.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::app {
namespace {

struct WallCli {
    std::string wall;
    bool json = false;
};

int runWall(const WallCli& c) {
    const wall::Wall w = wall::Wall::resolve(c.wall);
    if (c.json) {
        fmt::print("{}\n", w.toJson().dump(2));
        return 0;
    }
    const auto px = w.canvasPx();
    const auto canvas = w.canvas();
    fmt::print("wall         {}{}\n", w.name, w.description.empty() ? "" : " — " + w.description);
    fmt::print("layout       {} x {} tiles of {} x {} px, pixels {:.4g} x {:.4g} mm\n", w.columns,
               w.rows, w.tileWidthPx, w.tileHeightPx, w.pitchX() * 1000, w.pitchY() * 1000);
    fmt::print(
        "tile         {:.4g} x {:.4g} m active, bezels left {:.4g} right {:.4g} top {:.4g} bottom "
        "{:.4g} mm\n",
        w.tileWidthM, w.tileHeightM, w.bezel.left * 1000, w.bezel.right * 1000, w.bezel.top * 1000,
        w.bezel.bottom * 1000);
    fmt::print(
        "size         {:.0f} x {:.0f} px with bezels, {:.4g} x {:.4g} m; {} tiles, {:.1f} Mpx "
        "shown\n",
        px[0], px[1], canvas.width, canvas.height, w.tiles.size(), double(w.pixelCount()) / 1e6);
    fmt::print("viewer       {:.4g} m from the wall{}\n", w.defaultViewingDistance(),
               w.viewingDistance ? "" : " (default: the wall's larger side)");
    fmt::print("nodes        {}\n", w.nodes.size());
    for (size_t n = 0; n < w.nodes.size(); ++n) {
        std::string line;
        for (size_t i : w.tilesOfNode(int(n))) {
            const auto& t = w.tiles[i];
            line += fmt::format("  display {}: tile ({},{})", t.display, t.col, t.row);
            if (t.position)
                line += fmt::format(" at ({:.4g}, {:.4g}) m", (*t.position)[0], (*t.position)[1]);
        }
        fmt::print("  {:>3} {:<16}{}\n", n, w.nodes[n].host, line);
    }
    return 0;
}

CommandRegistration reg("wall", [](CLI::App& parent) -> CommandRun {
    auto* sub =
        parent.add_subcommand("wall", "Print and validate a wall (preset name or wall file)");
    auto c = std::make_shared<WallCli>();
    sub->add_option("WALL", c->wall,
                    "Preset (" + fmt::format("{}", fmt::join(wall::Wall::presetNames(), ", ")) +
                        ") or wall file (docs/WALLS.md)")
        ->required();
    sub->add_flag("--json", c->json, "Print the wall as canonical JSON (a valid wall file)");
    return [c] { return runWall(*c); };
});

}  // namespace
}  // namespace voxwall::app
