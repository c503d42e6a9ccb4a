// app/ViewOptions.h — the command-line options shared by the commands that look at a volume on a
// wall (plan, render): --wall, --view, --rotate, --zoom, --pan, --projection, --budget, --lod.
//
// Flags given on the command line override the values of a --view file. Values are checked
// when resolved (ValueError naming the option), so a command registers the options once and
// resolves them in its run function.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/node/FrameState.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/view/ViewParams.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::app {

struct ViewCli {
    std::string wall = "desktop";  ///< preset name or wall file
    std::string viewFile;          ///< --view FILE (empty: none)
    std::string rotate;            ///< "AX,AY,AZ" degrees (empty: from the view file / 0)
    std::string zoom;
    std::string pan;         ///< "X,Y" canvas fractions
    std::string projection;  ///< ortho | perspective
    std::string budget;      ///< voxels per tile, N or N with suffix k/M/G (powers of 1024)
    std::string lod;         ///< budget | screen
};

/// Registers the options on sub, storing into cli (which must outlive the parse).
void addViewOptions(CLI::App* sub, ViewCli& cli);

wall::Wall resolveWall(const ViewCli& cli);
/// The --view file (if any), then the flags over it.
view::ViewParams resolveView(const ViewCli& cli);
view::PlanOptions resolvePlanOptions(const ViewCli& cli);

/// --renderer cpu|gl|auto (CLI11 checks the name), into `renderer`.
void addRendererOption(CLI::App* sub, render::Renderer& renderer);
/// --method slice|raycast and --mode composite|mip|iso (CLI11 checks the names).
void addMethodModeOptions(CLI::App* sub, render::RenderParams& params,
                          const std::string& methodHelp, const std::string& modeHelp);

/// --channels, --blend, --channel-window: which channels of a multichannel store are shown.
struct ChannelCli {
    std::vector<int> shown;                     ///< --channels K[,K...] (empty: not given)
    std::optional<render::ChannelBlend> blend;  ///< --blend additive|max
    std::vector<std::string> windows;           ///< --channel-window K:LO,HI ...
};
/// Registers the options (CLI11 checks the syntax and the ranges 0..15).
void addChannelOptions(CLI::App* sub, ChannelCli& cli);
struct ChannelChoice {
    node::ChannelView view;
    std::vector<node::ChannelWindow> windows;
};
/// The flags over the --view file's "channels" and "blend", checked once against the store:
/// --channels and --channel-window name channels of a multichannel store (ValueError naming the
/// option and the store otherwise).
ChannelChoice resolveChannels(const ChannelCli& cli, const view::ViewParams& view,
                              const store::Manifest& m, const std::string& storeDir);

/// "16777216", "16M", "4k", "1G" -> voxels; ValueError naming option otherwise.
uint64_t parseVoxelCount(const std::string& option, const std::string& text);

}  // namespace voxwall::app
