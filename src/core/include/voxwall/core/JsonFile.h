// voxwall/core/JsonFile.h — the one way JSON is parsed from a file or a message: bounded in
// size, nesting depth and value count, in time linear in the text.
//
// Every JSON voxwall reads (transfer functions, view, wall and camera-path files, input scripts,
// store manifests, Zarr metadata, frame and tile messages between processes) goes through
// parseJson or readJsonFile. The text is parsed by nlohmann's SAX parser into a DOM built here:
// the parser keeps its own state in a stack (no recursion), and the builder stops at the first
// value past a limit, so a hostile file costs at most its limits' worth of memory and never
// overflows the stack. Deeper structures are refused before anything recurses over them
// (nlohmann's copy, comparison and dump are recursive). Errors are one FormatError naming the
// file (or the message's source) and the problem; no nlohmann text reaches the user unnamed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

namespace voxwall {

class InputFile;

struct JsonLimits {
    uint64_t maxBytes = uint64_t{16} << 20;  ///< the whole text
    int maxDepth = 64;                       ///< arrays and objects inside each other
    uint64_t maxValues = uint64_t{1} << 18;  ///< every value: scalars, arrays and objects
    bool comments = false;                   ///< allow // and /* */ comments (hand-written files)
};

/// Small hand-written or generated files and messages: view, wall and camera-path files, input
/// scripts, Zarr metadata, frame and tile messages (16 MiB, depth 64, 2^18 values). A value
/// costs at most some 100 bytes of memory (an empty object), so these stay under ~30 MB.
inline constexpr JsonLimits kJsonSmall{};
/// The same for files people write by hand (view and wall files): comments allowed.
inline constexpr JsonLimits kJsonHandWritten{kJsonSmall.maxBytes, kJsonSmall.maxDepth,
                                             kJsonSmall.maxValues, true};
/// ParaView colour maps: up to 2^20 points in each of RGBPoints and Points, 4 numbers a point.
inline constexpr JsonLimits kJsonTransferFunction{uint64_t{256} << 20, 64, uint64_t{1} << 24};
/// Store manifests: one record (some 14 values) per brick; bounded by what a store can hold.
inline constexpr JsonLimits kJsonManifest{uint64_t{1} << 30, 16, uint64_t{1} << 27};

/// Parses `text`; FormatError "<where>: ..." when it is not one valid JSON value within `limits`.
nlohmann::json parseJson(std::string_view text, const std::filesystem::path& where,
                         const JsonLimits& limits = kJsonSmall);

/// Reads and parses a regular file (IoError naming it if it cannot be opened, is a folder or a
/// FIFO); a file larger than limits.maxBytes is refused before it is read.
nlohmann::json readJsonFile(const std::filesystem::path& file,
                            const JsonLimits& limits = kJsonSmall);
nlohmann::json readJsonFile(const InputFile& file, const JsonLimits& limits = kJsonSmall);

}  // namespace voxwall
