// Helpers shared by the store tests: volumes in memory, temporary folders, convert options,
// manifests edited to be refused.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/MemoryReader.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::test {

struct TempDir {
    std::filesystem::path path;
    TempDir() {
        static int counter = 0;
        path = std::filesystem::temp_directory_path() /
               ("voxwall-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
};

/// A smooth-ish random volume: an ellipsoid of noisy values on a zero background.
inline std::vector<std::byte> blobVolume(Vec3i d, SampleType t, uint32_t seed) {
    std::mt19937 rng(seed);
    const uint32_t maxv = sampleMax(t);
    std::uniform_int_distribution<uint32_t> dist(0, maxv);
    std::vector<std::byte> data(size_t(d.product()) * sampleBytes(t));
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x) {
                const double u = (x + 0.5) / d.x - 0.5, v = (y + 0.5) / d.y - 0.5,
                             w = (z + 0.5) / d.z - 0.5;
                const uint32_t val = (u * u + v * v + w * w < 0.16) ? dist(rng) : 0;
                const size_t i = size_t((z * d.y + y) * d.x + x);
                if (t == SampleType::UInt8)
                    data[i] = std::byte(val);
                else {
                    data[2 * i] = std::byte(val & 0xff);
                    data[2 * i + 1] = std::byte(val >> 8);
                }
            }
    return data;
}

inline io::MemoryReader memoryReader(Vec3i d, SampleType t, std::vector<std::byte> data) {
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = t;
    info.format = "memory";
    return io::MemoryReader(info, std::move(data));
}

/// Convert options for a test store: the octree depth and wavelet levels, no progress output.
inline store::ConvertOptions quiet(int depth, int levels) {
    store::ConvertOptions o;
    o.depth = depth;
    o.levels = levels;
    o.quiet = true;
    return o;
}

inline nlohmann::json manifestOf(const std::filesystem::path& store) {
    return nlohmann::json::parse(readTextFile(store / store::kManifestName));
}

inline void writeManifest(const std::filesystem::path& store, const nlohmann::json& j) {
    std::ofstream(store / store::kManifestName) << j.dump(1);
}

/// Opening the store for reading (Manifest::load, then the first brick) must fail with
/// FormatError naming `mention` (the manifest unless said otherwise).
inline void expectCorrupt(const std::filesystem::path& store, const std::string& what,
                          const std::string& mention = store::kManifestName) {
    try {
        store::VolumeStore{store};
        ADD_FAILURE() << what << ": loaded";
    } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find(mention), std::string::npos)
            << what << ": " << e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << what << ": not a FormatError: " << e.what();
    }
}

/// Applies `edit` to the store's manifest, expects opening the store to refuse it
/// (expectCorrupt), and puts the manifest back.
inline void expectEditRefused(const std::filesystem::path& store, const std::string& what,
                              const std::function<void(nlohmann::json&)>& edit,
                              const std::string& mention = store::kManifestName) {
    const nlohmann::json good = manifestOf(store);
    nlohmann::json j = good;
    edit(j);
    writeManifest(store, j);
    expectCorrupt(store, what, mention);
    writeManifest(store, good);
}

}  // namespace voxwall::test
