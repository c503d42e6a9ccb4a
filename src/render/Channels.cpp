#include "voxwall/render/Channels.h"

#include <utility>

namespace voxwall::render {

namespace {
constexpr std::pair<Interpretation, std::string_view> kInterpretations[] = {
    {Interpretation::Grey, "grey"},
    {Interpretation::Rgb, "rgb"},
    {Interpretation::Rgba, "rgba"},
    {Interpretation::Multichannel, "multichannel"},
};
constexpr std::pair<ChannelBlend, std::string_view> kBlends[] = {
    {ChannelBlend::Additive, "additive"},
    {ChannelBlend::Max, "max"},
};

template <typename E, size_t N>
std::string_view nameIn(const std::pair<E, std::string_view> (&table)[N], E value) {
    for (const auto& [v, name] : table)
        if (v == value) return name;
    return "?";
}

template <typename E, size_t N>
std::optional<E> parseIn(const std::pair<E, std::string_view> (&table)[N], std::string_view s) {
    for (const auto& [v, name] : table)
        if (name == s) return v;
    return std::nullopt;
}
}  // namespace

std::string_view interpretationName(Interpretation i) {
    return nameIn(kInterpretations, i);
}
std::optional<Interpretation> parseInterpretation(std::string_view s) {
    return parseIn(kInterpretations, s);
}
std::string_view blendName(ChannelBlend b) {
    return nameIn(kBlends, b);
}
std::optional<ChannelBlend> parseBlend(std::string_view s) {
    return parseIn(kBlends, s);
}

TransferFunction channelRamp(const std::array<float, 3>& colour, std::string name) {
    return TransferFunction(std::move(name),
                            {{0.0, 0, 0, 0, 0}, {1.0, colour[0], colour[1], colour[2], 1}});
}

}  // namespace voxwall::render
