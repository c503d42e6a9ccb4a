// ViewOptions: registering and resolving the shared view options.
#include "ViewOptions.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include <fmt/format.h>

#include "Command.h"
#include "voxwall/core/Error.h"

namespace voxwall::app {

namespace {

/// CLI11's name map of an enum, from its one table of names (core/EnumNames.h).
template <class E, size_t N>
std::map<std::string, E> cliNames(const EnumName<E> (&table)[N]) {
    std::map<std::string, E> names;
    for (const auto& [value, name] : table) names.emplace(name, value);
    return names;
}

}  // namespace

void addViewOptions(CLI::App* sub, ViewCli& c) {
    sub->add_option("--wall", c.wall,
                    "Wall: a preset (" +
                        fmt::format("{}", fmt::join(wall::Wall::presetNames(), ", ")) +
                        ") or a wall file (docs/WALLS.md)")
        ->capture_default_str();
    sub->add_option("--view", c.viewFile, "View file (JSON, docs/WALLS.md); flags override it");
    sub->add_option("--rotate", c.rotate, "Rotation AX,AY,AZ in degrees (about x, then y, then z)");
    sub->add_option("--zoom", c.zoom, "Zoom; 1 = the volume's longest edge spans the wall height");
    sub->add_option("--pan", c.pan, "Pan X,Y in wall widths / heights (y up)");
    sub->add_option("--projection", c.projection, "ortho (default) or perspective");
    sub->add_option("--budget", c.budget,
                    "Max voxels per tile texture (e.g. 16777216, 16M; default 16M)")
        ->transform(voxelCount());
    sub->add_option("--lod", c.lod,
                    "Level policy: budget (the paper) or screen (also no finer than a pixel)");
}

wall::Wall resolveWall(const ViewCli& c) {
    return wall::Wall::resolve(c.wall);
}

view::ViewParams resolveView(const ViewCli& c) {
    view::ViewParams p =
        c.viewFile.empty() ? view::ViewParams{} : view::ViewParams::load(c.viewFile);
    if (!c.rotate.empty()) {
        const auto r = parseList("--rotate", c.rotate, 3);
        p.rotateDeg = {r[0], r[1], r[2]};
    }
    if (!c.pan.empty()) {
        const auto v = parseList("--pan", c.pan, 2);
        p.pan.x = v[0];
        p.pan.y = v[1];
    }
    if (!c.zoom.empty()) {
        const double z = parseList("--zoom", c.zoom, 1)[0];
        if (!(z > 0) || !std::isfinite(z))
            throw ValueError(fmt::format("--zoom: '{}' is not a positive number", c.zoom));
        p.zoom = z;
    }
    if (!c.projection.empty()) {
        const auto proj = view::parseProjection(c.projection);
        if (!proj)
            throw ValueError(
                fmt::format("--projection: '{}' is not ortho or perspective", c.projection));
        p.projection = *proj;
    }
    p.validate("view");
    return p;
}

std::optional<uint64_t> parseVoxelCount(const std::string& text) {
    std::string digits = text;
    uint64_t unit = 1;
    if (!digits.empty()) {
        switch (digits.back()) {
            case 'k':
            case 'K':
                unit = uint64_t{1} << 10;
                break;
            case 'm':
            case 'M':
                unit = uint64_t{1} << 20;
                break;
            case 'g':
            case 'G':
                unit = uint64_t{1} << 30;
                break;
            default:
                break;
        }
        if (unit != 1) digits.pop_back();
    }
    const bool allDigits = !digits.empty() && digits.size() <= 12 &&
                           digits.find_first_not_of("0123456789") == std::string::npos;
    if (!allDigits || std::stoull(digits) == 0) return std::nullopt;
    return std::stoull(digits) * unit;
}

CLI::Validator voxelCount() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            const auto voxels = parseVoxelCount(text);
            if (!voxels)
                return fmt::format("'{}' is not a positive voxel count (e.g. 16777216 or 16M)",
                                   text);
            text = std::to_string(*voxels);
            return {};
        },
        "VOXELS", "");
}

namespace {

/// A number accepted by `accept`, else "'TEXT' what".
CLI::Validator numberThat(std::function<bool(double)> accept, const std::string& what) {
    return CLI::Validator(
        [accept, what](std::string& text) -> std::string {
            // Not a number: CLI11's own conversion error says so ("Could not convert").
            double v = 0;
            if (!CLI::detail::lexical_cast(text, v) || accept(v)) return {};
            return fmt::format("'{}' {}", text, what);
        },
        "", "");
}

}  // namespace

CLI::Validator positiveNumber() {
    return numberThat([](double v) { return v > 0; }, "must be positive");
}
CLI::Validator nonNegativeNumber() {
    return numberThat([](double v) { return v >= 0; }, "must be >= 0");
}
CLI::Validator numberAtLeast(double least) {
    return numberThat([least](double v) { return v >= least; },
                      fmt::format("must be >= {}", least));
}
CLI::Validator numberIn(double lo, double hi, bool aboveLo) {
    return numberThat(
        [=](double v) { return std::isfinite(v) && v <= hi && (aboveLo ? v > lo : v >= lo); },
        fmt::format("is not a number in {}{}, {}]", aboveLo ? "(" : "[", lo, hi));
}

namespace {

/// "K:LO,HI" -> a channel window; nullopt unless K is 0..15 and LO < HI are finite.
std::optional<node::ChannelWindow> parseChannelWindow(const std::string& text) {
    const auto colon = text.find(':');
    if (colon == std::string::npos || colon == 0) return std::nullopt;
    int k = 0;
    if (!CLI::detail::lexical_cast(text.substr(0, colon), k) || k < 0 || k > 15)
        return std::nullopt;
    const std::string range = text.substr(colon + 1);
    const auto comma = range.find(',');
    double lo = 0, hi = 0;
    if (comma == std::string::npos || !CLI::detail::lexical_cast(range.substr(0, comma), lo) ||
        !CLI::detail::lexical_cast(range.substr(comma + 1), hi) || !std::isfinite(lo) ||
        !std::isfinite(hi) || !(lo < hi))
        return std::nullopt;
    return node::ChannelWindow{k, lo, hi};
}

}  // namespace

void addChannelOptions(CLI::App* sub, ChannelCli& c) {
    sub->add_option("--channels", c.shown,
                    "Channels of a multichannel store to show: K[,K...] (0-based; default all)")
        ->delimiter(',')
        ->check(CLI::Range(0, 15));
    sub->add_option("--blend", c.blend,
                    "How a multichannel store's channels combine: additive (default) or max")
        ->transform(CLI::CheckedTransformer(cliNames(render::kBlendNames), CLI::ignore_case));
    sub->add_option("--channel-window", c.windows,
                    "K:LO,HI: channel K's window in stored values (default: its 0.5-99.5 % "
                    "percentiles); repeatable")
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                return parseChannelWindow(text)
                           ? std::string()
                           : fmt::format("'{}' is not K:LO,HI (K in 0..15, LO < HI)", text);
            },
            "K:LO,HI", ""));
}

ChannelChoice resolveChannels(const ChannelCli& c, const view::ViewParams& view,
                              const store::Manifest& m, const std::string& storeDir) {
    ChannelChoice out;
    const int nch = m.channelCount();
    const bool multi = m.interpretation == io::Interpretation::Multichannel;
    std::vector<int> shown = c.shown;
    std::string from = "--channels";
    if (shown.empty() && view.channels) {
        shown = *view.channels;
        from = "the view file's \"channels\"";
    }
    auto refuse = [&](const std::string& option) {
        throw ValueError(fmt::format(
            "{}: {} picks channels of a multichannel store; this store is {} ({} channel{})",
            storeDir, option, io::toString(m.interpretation), nch, nch == 1 ? "" : "s"));
    };
    if (!shown.empty()) {
        for (size_t i = 0; i < shown.size(); ++i)
            if (std::find(shown.begin(), shown.begin() + i, shown[i]) != shown.begin() + i)
                throw ValueError(fmt::format("{}: channel {} given twice", from, shown[i]));
        if (!multi) refuse(from);
        out.view.visible = 0;
        for (int k : shown) {
            if (k >= nch)
                throw ValueError(
                    fmt::format("{}: {}: channel {} is not in the store (channels "
                                "0..{})",
                                storeDir, from, k, nch - 1));
            out.view.visible |= 1u << k;
        }
        out.view.active = shown.front();
    }
    if (c.blend)
        out.view.blend = *c.blend;
    else if (view.blend)
        out.view.blend = *render::parseBlend(*view.blend);  // checked by ViewParams
    for (const auto& text : c.windows) {
        const auto w = parseChannelWindow(text);
        VOXWALL_CHECK(w.has_value());  // the option's validator
        if (!multi) refuse("--channel-window");
        if (w->channel >= nch)
            throw ValueError(
                fmt::format("{}: --channel-window: channel {} is not in the store "
                            "(channels 0..{})",
                            storeDir, w->channel, nch - 1));
        out.windows.push_back(*w);
    }
    return out;
}

view::PlanOptions resolvePlanOptions(const ViewCli& c) {
    view::PlanOptions o;
    if (c.budget) o.budget = *c.budget;
    if (!c.lod.empty()) {
        if (c.lod == "budget")
            o.lod = view::PlanOptions::Budget;
        else if (c.lod == "screen")
            o.lod = view::PlanOptions::Screen;
        else
            throw ValueError(fmt::format("--lod: '{}' is not budget or screen", c.lod));
    }
    return o;
}

void addRendererOption(CLI::App* sub, render::Renderer& renderer) {
    sub->add_option("--renderer", renderer,
                    "cpu, gl or auto: what draws the tiles on each node (auto: gl on a hardware "
                    "GL device, cpu where the only GL is a software rasterizer or there is none)")
        ->transform(CLI::CheckedTransformer(cliNames(render::kRendererNames), CLI::ignore_case))
        ->default_str(std::string(render::rendererName(renderer)));
}

void addMethodModeOptions(CLI::App* sub, render::RenderParams& params,
                          const std::string& methodHelp, const std::string& modeHelp) {
    sub->add_option("--method", params.method, methodHelp)
        ->transform(CLI::CheckedTransformer(cliNames(render::kMethodNames), CLI::ignore_case))
        ->default_str(std::string(render::methodName(params.method)));
    sub->add_option("--mode", params.mode, modeHelp)
        ->transform(CLI::CheckedTransformer(cliNames(render::kModeNames), CLI::ignore_case))
        ->default_str(std::string(render::modeName(params.mode)));
}

void addJobOptions(CLI::App* sub, JobCli& c, const JobHelp& help) {
    sub->add_option("STORE", c.store, "Store folder (made by voxwall convert)")->required();
    addViewOptions(sub, c.view);
    addMethodModeOptions(sub, c.params, help.method, help.mode);
    sub->add_option("--tf", c.tf, help.tf)->capture_default_str();
    sub->add_option("--samples", c.params.samplesPerVoxel,
                    "Samples per voxel edge of the rendered level")
        ->check(numberThat([](double v) { return v > 0 && v <= 16; }, "is not in (0, 16]"))
        ->capture_default_str();
    sub->add_option("--fallback-budget", c.fallbackBudget, help.fallbackBudget)
        ->transform(voxelCount());
    sub->add_option("--refine-ms", c.refineMs, help.refineMs)
        ->check(nonNegativeNumber())
        ->capture_default_str();
    addRendererOption(sub, c.renderer);
    addChannelOptions(sub, c.channels);
}

node::RenderRequest resolveJob(const JobCli& c) {
    node::RenderRequest r;
    auto& job = r.job;
    job.storeDir = c.store;
    job.wall = resolveWall(c.view);
    job.view = resolveView(c.view);
    job.plan = resolvePlanOptions(c.view);
    job.tf = render::TransferFunction::resolve(c.tf);
    job.params = c.params;
    if (c.fallbackBudget) job.fallbackBudget = *c.fallbackBudget;
    job.refineMs = c.refineMs;
    r.node.renderer = c.renderer;
    return r;
}

void resolveJobChannels(const JobCli& c, const store::Manifest& m, node::Job& job) {
    auto channels = resolveChannels(c.channels, job.view, m, c.store);
    job.channels = channels.view;
    job.channelWindows = std::move(channels.windows);
}

}  // namespace voxwall::app
