// voxwall/core/EnumNames.h — an enum's names, written once as a table and read both ways.
//
//   constexpr std::pair<Mode, std::string_view> kModes[] = {{Mode::Mip, "mip"}, ...};
//   enumName(kModes, Mode::Mip) == "mip";  enumValue(kModes, "mip") == Mode::Mip
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <utility>

namespace voxwall {

template <class E>
using EnumName = std::pair<E, std::string_view>;

/// The name of `value` in `table`; `otherwise` when the table lacks it.
template <class E, size_t N>
constexpr std::string_view enumName(const EnumName<E> (&table)[N], E value,
                                    std::string_view otherwise = "?") {
    for (const auto& [v, name] : table)
        if (v == value) return name;
    return otherwise;
}

/// The value named `name` in `table` (exactly, case and all); nullopt for any other name.
template <class E, size_t N>
constexpr std::optional<E> enumValue(const EnumName<E> (&table)[N], std::string_view name) {
    for (const auto& [v, n] : table)
        if (n == name) return v;
    return std::nullopt;
}

}  // namespace voxwall
