// FileHead.h — the first bytes of a file, for the readers' looksLike() magic-byte checks.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace voxwall::io {

/// The first `n` bytes of `path` (fewer when the file is shorter); empty for anything that is
/// not a regular file (a FIFO would block the open) or cannot be opened.
inline std::string fileHead(const std::filesystem::path& path, size_t n) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return {};
    std::ifstream f(path, std::ios::binary);
    std::string head(n, '\0');
    f.read(head.data(), std::streamsize(n));
    head.resize(size_t(f.gcount()));
    return head;
}

}  // namespace voxwall::io
