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

#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/view/ViewParams.h"

namespace voxwall::node {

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
