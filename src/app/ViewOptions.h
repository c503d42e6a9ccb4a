// app/ViewOptions.h — the command-line options shared by the commands that look at a volume on a
// wall: the view options of plan, render and view (--wall, --view, --rotate, --zoom, --pan,
// --projection, --budget, --lod), and the job options render and view share (JobCli: --method,
// --mode, --tf, --samples, --fallback-budget, --refine-ms, --renderer, --channels, --blend,
// --channel-window), resolved into the job description (node::RenderRequest, node/Job.h).
//
// Flags given on the command line override the values of a --view file. A value is checked
// once: by its CLI11 validator when the command line is parsed (a number's range, a voxel
// count, a name), or when resolved (ValueError naming the option) where the check needs more
// than the flag (a --view file, the store's manifest).
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/node/FrameState.h"
#include "voxwall/node/Job.h"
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
    std::string pan;                 ///< "X,Y" canvas fractions
    std::string projection;          ///< ortho | perspective
    std::optional<uint64_t> budget;  ///< --budget: voxels per tile (N, or N with k/M/G)
    std::string lod;                 ///< budget | screen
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

/// "16777216", "16M", "4k", "1G" (suffixes in powers of 1024) -> voxels; nullopt otherwise.
std::optional<uint64_t> parseVoxelCount(const std::string& text);
/// CLI11 validators: a voxel count (the option stores the voxels), and numbers
/// (CLI11's PositiveNumber and NonNegativeNumber let NaN through).
CLI::Validator voxelCount();
CLI::Validator positiveNumber();
CLI::Validator nonNegativeNumber();
CLI::Validator numberAtLeast(double least);
/// A finite number in [lo, hi], or (lo, hi] when `aboveLo` (NaN and infinities refused).
CLI::Validator numberIn(double lo, double hi, bool aboveLo = false);

/// The flags `render` and `view` share, for the job description.
struct JobCli {
    std::string store;
    ViewCli view;
    render::RenderParams params;  ///< --method, --mode, --samples
    std::string tf = "gray";
    std::optional<uint64_t> fallbackBudget;
    double refineMs = 250;
    render::Renderer renderer = render::Renderer::Auto;
    ChannelCli channels;
};
/// The help texts that differ between the commands.
struct JobHelp {
    std::string method, mode, tf, fallbackBudget, refineMs;
};
/// Registers STORE, the view options and the job options on sub, each with its validator.
void addJobOptions(CLI::App* sub, JobCli& cli, const JobHelp& help);
/// The request the flags describe (node/Job.h): store, wall, view, plan, TF, render parameters,
/// fallback budget, refinement step, renderer. The rest keeps node::RenderRequest's defaults
/// for the command to set; the channels need the store (resolveJobChannels).
node::RenderRequest resolveJob(const JobCli& cli);
/// The channels shown, checked against the store's manifest (resolveChannels), into job.
void resolveJobChannels(const JobCli& cli, const store::Manifest& m, node::Job& job);

}  // namespace voxwall::app
