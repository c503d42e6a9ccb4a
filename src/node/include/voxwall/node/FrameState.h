// voxwall/node/FrameState.h — what the front-end broadcasts to every render node each frame.
//
// The paper's master-slave loop (sections 4.2, 5.2): the master owns the view and the
// refinement counter, the slaves only draw what they are told. A frame state is complete (no
// deltas), so a node can apply any frame without knowing the ones before it; the transfer
// function is the exception, sent only when it changes because its table is 16 KiB.
//
// Levels: every tile shows max(targetLevel, its own budget level) once the view is still and
// the target is finer than the fallback texture's level; while interacting, or while the target
// is at or above the fallback's level, every tile shows the fallback texture.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "voxwall/render/Channels.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/view/ViewParams.h"

namespace voxwall::node {

/// Which channels of a multichannel volume are shown and how they combine (render/Channels.h),
/// the same on every node. Channel c is shown if bit c of `visible` is set (C <= 16); `active`
/// is the channel the viewer's keys act on (the HUD marks it). Rgb/rgba volumes show every
/// channel; grey ones ignore this.
struct ChannelView {
    static constexpr int kMaxChannels = 16;
    uint32_t visible = 0xffff;
    int active = 0;
    render::ChannelBlend blend = render::ChannelBlend::Additive;
    bool shown(int c) const { return c >= 0 && c < kMaxChannels && ((visible >> c) & 1u) != 0; }
    bool operator==(const ChannelView&) const = default;
};

/// --channel-window K:LO,HI: channel K's window in stored values, instead of its default.
struct ChannelWindow {
    int channel = 0;
    double lo = 0, hi = 1;
    bool operator==(const ChannelWindow&) const = default;
};

struct FrameState {
    int64_t frame = 0;
    view::ViewParams view;
    bool interacting = false;  ///< the user is moving the volume: fallback texture everywhere
    int targetLevel = 0;       ///< the refinement clock's level (0 = finest)
    /// Plain (single-picture) render: each node waits for its tiles' final levels instead of
    /// showing what is loaded; targetLevel is then 0.
    bool waitForLoads = false;
    bool quit = false;  ///< no frame: the nodes write their last tiles and leave
    std::optional<render::TransferFunction> tf;  ///< set on frame 0 and when it changes
    std::optional<render::Method> method;        ///< set when it changes (viewer key M)
    std::optional<render::Mode> mode;            ///< set when it changes (viewer key O)
    /// Set when it changes: the fallback texture's voxel budget (the viewer makes it coarser
    /// until a fallback frame of the whole wall meets --min-fps).
    std::optional<uint64_t> fallbackBudget;
    /// Set when it changes (viewer keys 1-9, C, B): the channels shown, the active one, the blend.
    std::optional<ChannelView> channels;

    nlohmann::json toJson() const;
    /// FormatError if a key is missing or malformed (a version mismatch between nodes).
    static FrameState fromJson(const nlohmann::json& j);
    std::string serialize() const { return toJson().dump(); }
    static FrameState parse(std::string_view bytes);
};

/// The transfer function as data (its lookup table and window), rebuilt exactly on a node.
nlohmann::json transferFunctionToJson(const render::TransferFunction& tf);
render::TransferFunction transferFunctionFromJson(const nlohmann::json& j);

}  // namespace voxwall::node
