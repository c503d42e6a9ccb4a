#include "voxwall/render/Channels.h"

#include "voxwall/core/EnumNames.h"

namespace voxwall::render {

std::string_view blendName(ChannelBlend b) {
    return enumName(kBlendNames, b);
}
std::optional<ChannelBlend> parseBlend(std::string_view s) {
    return enumValue(kBlendNames, s);
}

TransferFunction channelRamp(const std::array<float, 3>& colour, std::string name) {
    return TransferFunction(std::move(name),
                            {{0.0, 0, 0, 0, 0}, {1.0, colour[0], colour[1], colour[2], 1}});
}

}  // namespace voxwall::render
