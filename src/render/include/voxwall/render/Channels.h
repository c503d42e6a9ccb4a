// voxwall/render/Channels.h — how the channels of a colour or multi-channel volume are shown
// (docs/ARCHITECTURE.md, "Channels"). Both backends (GL and CPU) draw from these settings, so a
// tile looks the same whichever drew it.
//
// A level volume holds C channels of one sample type, interleaved (LevelData::channels: voxel
// i's channel c is sample i * C + c). The interpretation says what they mean:
// - Grey (C = 1): the backend's transfer function over its window.
// - Rgb (C = 3): the colour comes from the data: each of R, G, B mapped through `window` to
//   [0, 1]. The opacity comes from the backend's transfer function (its alpha only) over the
//   luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of the stored values, through the TF's window.
//   MIP keeps the sample of largest luminance; iso finds the luminance surface and shades the
//   data's colour.
// - Rgba (C = 4): colour as Rgb; opacity from the alpha channel mapped through `window` to
//   [0, 1], taken like the TF's alpha (the opacity of one opacity unit, corrected per sample).
//   MIP keeps the sample of largest luminance with its own A; iso as Rgb (opaque).
// - Multichannel (any C): channel c is classified by its own TF (`ChannelStyle::tf`: colour
//   and opacity over u_c = (v_c - lo_c) / (hi_c - lo_c), its window), each visible channel is
//   ray cast on its own in the frame's mode (composite, MIP, iso), and the channels' pictures
//   (premultiplied RGBA) are combined: Additive = their sum, each component clamped to 1; Max =
//   the largest per component. A hidden channel contributes nothing, so turning a channel off
//   removes exactly its picture. This is how fluorescence viewers (napari, BigDataViewer,
//   Neuroglancer) blend channels.
// C > 1 is ray cast on both backends, leaping empty space as grey does (rgba: cells whose A is
// transparent through the window; rgb: whose luminance the TF makes transparent; multichannel:
// where every visible channel's TF is), and sliced on GL.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "voxwall/core/EnumNames.h"
#include "voxwall/core/Interpretation.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

/// The most channels a backend draws (TileBackend::setChannels refuses more).
inline constexpr int kMaxDrawnChannels = 16;

/// Rgb / Rgba: the luminance's weights (Rec. 709), Y = kLumR R + kLumG G + kLumB B.
inline constexpr float kLumR = 0.2126f, kLumG = 0.7152f, kLumB = 0.0722f;

/// What the channels are (core/Interpretation.h: the readers' and the manifest's enum).
using ::voxwall::Interpretation;
using ::voxwall::parseInterpretation;
using ::voxwall::toString;

enum class ChannelBlend { Additive, Max };
inline constexpr EnumName<ChannelBlend> kBlendNames[] = {{ChannelBlend::Additive, "additive"},
                                                         {ChannelBlend::Max, "max"}};

std::string_view blendName(ChannelBlend b);  ///< additive, max
std::optional<ChannelBlend> parseBlend(std::string_view s);

/// One channel of a multichannel volume as shown.
struct ChannelStyle {
    std::string name;
    std::array<float, 3> colour{1, 1, 1};  ///< linear RGB in [0, 1]: the display colour
    /// Colour and opacity over the channel's window (TransferFunction::window(): stored values
    /// of this channel); by default channelRamp(colour) over a percentile window.
    TransferFunction tf;
    bool visible = true;
};

struct ChannelSettings {
    Interpretation interpretation = Interpretation::Grey;
    /// Rgb / Rgba: stored values mapped to [0, 1] for every colour channel (and alpha).
    std::array<double, 2> window{0, 255};
    /// Multichannel: one entry per channel of the volume (C entries).
    std::vector<ChannelStyle> channels;
    ChannelBlend blend = ChannelBlend::Additive;
};

/// The default TF of a fluorescence channel: colour ramps from black to `colour` and opacity
/// from 0 to 1 over u in [0, 1].
TransferFunction channelRamp(const std::array<float, 3>& colour, std::string name = "channel");

}  // namespace voxwall::render
