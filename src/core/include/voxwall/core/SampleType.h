// voxwall/core/SampleType.h — the scalar sample types a store holds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace voxwall {

enum class SampleType : uint8_t { UInt8, UInt16 };

constexpr size_t sampleBytes(SampleType t) {
    return t == SampleType::UInt8 ? 1 : 2;
}
constexpr uint32_t sampleMax(SampleType t) {
    return t == SampleType::UInt8 ? 255u : 65535u;
}
constexpr std::string_view sampleTypeName(SampleType t) {
    return t == SampleType::UInt8 ? "uint8" : "uint16";
}
inline std::optional<SampleType> parseSampleType(std::string_view s) {
    if (s == "uint8" || s == "u8") return SampleType::UInt8;
    if (s == "uint16" || s == "u16") return SampleType::UInt16;
    return std::nullopt;
}

}  // namespace voxwall
