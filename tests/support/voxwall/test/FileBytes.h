// voxwall/test/FileBytes.h — a whole file's bytes (test support, header-only).
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace voxwall::test {

/// The bytes of `p` (empty when it cannot be read).
inline std::vector<std::byte> readFileBytes(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const auto* first = reinterpret_cast<const std::byte*>(c.data());
    return std::vector<std::byte>(first, first + c.size());
}

}  // namespace voxwall::test
