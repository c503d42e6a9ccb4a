// TileBackend.cpp — what the GL and CPU backends share: names, the channel checks.
#include "voxwall/render/TileBackend.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "voxwall/core/EnumNames.h"
#include "voxwall/core/Error.h"

namespace voxwall::render {

std::string_view rendererName(Renderer r) {
    return enumName(kRendererNames, r);
}

bool isSoftwareGl(std::string_view description) {
    std::string s(description);
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* name : {"llvmpipe", "softpipe", "swrast"})
        if (s.find(name) != std::string::npos) return true;
    return false;
}

ChannelSettings checkedChannels(const ChannelSettings& settings, int count) {
    const int expected = settings.interpretation == Interpretation::Grey  ? 1
                         : settings.interpretation == Interpretation::Rgb ? 3
                         : settings.interpretation == Interpretation::Rgba
                             ? 4
                             : int(settings.channels.size());
    if (expected != count)
        throw ValueError(fmt::format("{} channel settings for a volume of {} channel(s)",
                                     toString(settings.interpretation), count));
    if (count < 1 || count > kMaxDrawnChannels)
        throw ValueError(
            fmt::format("{} channels: at most {} are drawn", count, kMaxDrawnChannels));
    const auto& w = settings.window;
    if (!(std::isfinite(w[0]) && std::isfinite(w[1]) && w[0] < w[1]))
        throw ValueError(
            fmt::format("colour window [{}, {}]: needs lo < hi (stored values)", w[0], w[1]));
    for (const auto& ch : settings.channels)
        if (const auto& cw = ch.tf.window(); cw && !((*cw)[0] < (*cw)[1]))
            throw ValueError(fmt::format("channel {}: window [{}, {}] needs lo < hi", ch.name,
                                         (*cw)[0], (*cw)[1]));
    return settings;
}

void checkDrawable(const TileVolume& volume, const ChannelSettings& settings) {
    if (volume.channels() > 1 && settings.interpretation == Interpretation::Grey)
        throw ValueError(fmt::format(
            "a {}-channel volume is drawn as rgb, rgba or multichannel (setChannels), not grey",
            volume.channels()));
}

}  // namespace voxwall::render
