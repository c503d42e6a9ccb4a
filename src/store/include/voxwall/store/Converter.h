// voxwall/store/Converter.h — slices in, octree-wavelet store out (the paper's VolCon + Compress
// in one streaming pass).
//
// The input is read one brick layer (a slab of brickSize.z slices) at a time, so peak memory is
// about two slabs (the one being encoded and the next one being read) plus one brick of scratch
// per thread, whatever the volume size. Bricks of a slab are encoded in parallel. The store is
// written into STORE.partial, locked against a second convert, and moved into place by one rename
// after its manifest (StoreOutput.h): an interrupted convert never leaves a folder that reads as
// a store, a failed one removes what it wrote, and --force replaces only a proven store.
//
// Channels: every channel of the reader (samples interleaved, channel fastest) goes into the
// store; a brick is empty (not stored) only if every channel is at most the background. The
// threshold (lossy coding) is for single-channel input only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/io/VolumeReader.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::store {

/// The reversible colour transform of 8-bit rgb/rgba input (ColourTransform.h): Auto tries it on
/// the first (up to 8) non-empty bricks and keeps it if they code smaller with it than without.
/// None is the default: with the transform, coarse levels are within 2 (not the 1.5 of
/// docs/ARCHITECTURE.md, "Levels") of the box mean, for ~2% of store size (docs/FORMATS.md, "Colour
/// transform").
enum class ColourTransformChoice { Auto, None, Rct };

struct ConvertOptions {
    std::optional<int> depth;  ///< octree depth; default defaultDepth(dims)
    int levels = 3;            ///< wavelet steps: levels 0..levels are stored in every brick
    /// Levels above the bricks are added until the coarsest has at most this many voxels.
    uint64_t topVoxels = kDefaultTopVoxels;
    uint32_t background = 0;  ///< bricks with every voxel <= background are not stored
    uint32_t threshold = 0;   ///< zero detail coefficients with |c| <= threshold (0: lossless)
    unsigned threads = 0;     ///< 0: all cores
    int zstdLevel = 1;
    ColourTransformChoice colourTransform = ColourTransformChoice::None;
    bool force = false;     ///< replace an existing store
    bool quiet = false;     ///< no progress output
    nlohmann::json source;  ///< recorded in the manifest (input path, format, ...)
    /// Called on the calling thread after each brick layer with the input bytes done and the
    /// total (a front-end's progress display). What it throws abandons the convert: the
    /// exception propagates and nothing of the store is left (how Python's Ctrl-C stops it).
    std::function<void(uint64_t done, uint64_t total)> onLayer;
};

struct ConvertStats {
    double seconds = 0;
    uint64_t slabBytes = 0;  ///< bytes of one input slab (the converter holds two)
};

/// The manifest's "source" of a convert: {"input", "format", "tool", "created" (UTC, ISO 8601)}.
nlohmann::json sourceRecord(const std::string& input, const std::string& format,
                            const std::string& tool);

/// Converts `reader` into a new store at `storeDir`. Throws IoError if storeDir exists (unless
/// force, and then unless it is a store of only its own files) or another convert is writing it,
/// ValueError on bad options, and whatever the reader throws; never leaves a store behind on
/// failure.
Manifest convertVolume(io::VolumeReader& reader, const std::filesystem::path& storeDir,
                       const ConvertOptions& options, ConvertStats* stats = nullptr);

}  // namespace voxwall::store
