// DicomGdcm.h — the boundary between the DICOM reader (DicomSeriesReader.cpp, in voxwall_io) and
// its GDCM side (gdcm/DicomGdcm.cpp, the shared module libvoxwall_gdcm.so).
//
// Why a module: GDCM's libraries (with libcrypto, OpenJPEG, CharLS, three libjpeg builds) and the
// DICOM dictionary GDCM builds in a static initialiser are most of a voxwall process's start-up
// cost (its relocations and allocations; docs/BENCHMARKS.md), which every command that reads no
// DICOM would pay for nothing. The reader loads the module (dlopen) when it first
// opens DICOM, in the parent, before it forks: its children (ForkedCall.h), where every GDCM call
// runs, inherit it. The module is self-contained (header-only voxwall code, GDCM, fmt): it needs
// no symbol of the executable.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io::dicom {

namespace fs = std::filesystem;

// One frame of the volume: a single-frame file (frame 0) or a frame of a multi-frame file.
struct FrameRef {
    fs::path file;
    uint32_t frame = 0;
    double slope = 1, intercept = 0;
};

// What the header scan finds, as it crosses from the forked child to the reader.
struct Scanned {
    std::vector<FrameRef> frames;
    SourceInfo info;
    ScalarType stored = ScalarType::UInt16;
    int32_t channels = 1;           // samples per pixel in the files
    std::vector<int32_t> selected;  // of them, in output order
    uint32_t framesPerFile = 1;     // of the multi-frame file, or 1
    bool perSliceRescale = false;
    std::string warning;  // printed by the parent (the child's stderr is not the terminal)
};

struct Out {
    std::vector<std::byte> b;
    template <class T>
    void put(const T& v) {
        const size_t at = b.size();
        b.resize(at + sizeof(T));
        std::memcpy(b.data() + at, &v, sizeof(T));
    }
    void put(const std::string& s) {
        put(uint64_t(s.size()));
        const size_t at = b.size();
        b.resize(at + s.size());
        std::memcpy(b.data() + at, s.data(), s.size());
    }
};

struct In {
    std::span<const std::byte> b;
    size_t at = 0;
    template <class T>
    T get() {
        VOXWALL_CHECK(at + sizeof(T) <= b.size());
        T v;
        std::memcpy(&v, b.data() + at, sizeof(T));
        at += sizeof(T);
        return v;
    }
    std::string str() {
        const auto n = get<uint64_t>();
        VOXWALL_CHECK(n <= b.size() - at);
        std::string s(reinterpret_cast<const char*>(b.data() + at), size_t(n));
        at += size_t(n);
        return s;
    }
};

inline std::vector<std::byte> encode(const Scanned& s) {
    Out o;
    o.put(uint64_t(s.frames.size()));
    for (const auto& f : s.frames) {
        o.put(f.file.string());
        o.put(f.frame);
        o.put(f.slope);
        o.put(f.intercept);
    }
    o.put(s.info.dims.x);
    o.put(s.info.dims.y);
    o.put(s.info.dims.z);
    o.put(uint8_t(s.info.type));
    for (double d : s.info.spacing) o.put(d);
    o.put(s.info.format);
    o.put(s.info.slope);
    o.put(s.info.intercept);
    o.put(uint8_t(s.stored));
    o.put(s.channels);
    o.put(uint64_t(s.selected.size()));
    for (const int32_t k : s.selected) o.put(k);
    o.put(uint64_t(s.info.channels.size()));
    for (const auto& c : s.info.channels) {
        o.put(c.name);
        o.put(c.colour);
    }
    o.put(uint8_t(s.info.interpretation));
    o.put(s.framesPerFile);
    o.put(uint8_t(s.perSliceRescale));
    o.put(s.warning);
    return std::move(o.b);
}

inline Scanned decode(std::span<const std::byte> b) {
    In in{b};
    Scanned s;
    const auto n = in.get<uint64_t>();
    for (uint64_t i = 0; i < n; ++i) {
        FrameRef f;
        f.file = in.str();
        f.frame = in.get<uint32_t>();
        f.slope = in.get<double>();
        f.intercept = in.get<double>();
        s.frames.push_back(std::move(f));
    }
    s.info.dims.x = in.get<int64_t>();
    s.info.dims.y = in.get<int64_t>();
    s.info.dims.z = in.get<int64_t>();
    s.info.type = ScalarType(in.get<uint8_t>());
    for (double& d : s.info.spacing) d = in.get<double>();
    s.info.format = in.str();
    s.info.slope = in.get<double>();
    s.info.intercept = in.get<double>();
    s.stored = ScalarType(in.get<uint8_t>());
    s.channels = in.get<int32_t>();
    const auto selected = in.get<uint64_t>();
    VOXWALL_CHECK(selected <= 64);
    for (uint64_t i = 0; i < selected; ++i) s.selected.push_back(in.get<int32_t>());
    const auto channels = in.get<uint64_t>();
    VOXWALL_CHECK(channels >= 1 && channels <= uint64_t(kMaxChannels));
    s.info.channels.clear();
    for (uint64_t i = 0; i < channels; ++i) {
        ChannelInfo c;
        c.name = in.str();
        c.colour = in.get<std::array<uint8_t, 3>>();
        s.info.channels.push_back(std::move(c));
    }
    s.info.interpretation = Interpretation(in.get<uint8_t>());
    s.framesPerFile = in.get<uint32_t>();
    s.perSliceRescale = in.get<uint8_t>() != 0;
    s.warning = in.str();
    return s;
}

/// What the scan needs: the files, their Transfer Syntax UIDs (from the reader's own File Meta
/// walk) and the options that choose a series and a volume.
struct ScanRequest {
    fs::path input;
    std::vector<fs::path> files;
    std::map<fs::path, std::string> transferSyntax;
    std::string series;
    std::optional<int> volume;
};

/// Slices [z0, z0 + count) of a scanned series, decoded into dst (count slices of sliceBytes).
struct DecodeRequest {
    std::vector<FrameRef> slices;  // all of them, in z order
    int64_t width = 0, height = 0;
    ScalarType stored = ScalarType::UInt16;
    int channels = 1;
    std::vector<int> selected;
    uint32_t framesPerFile = 1;
    bool perSliceRescale = false;
    uint64_t sliceBytes = 0;
    int64_t z0 = 0, count = 0;
};

/// The module's functions; each throws voxwall errors (FormatError, ValueError) naming the file.
/// `progress(i)` says the call now works on files[i] (scan) or slice i (decode).
struct GdcmApi {
    uint32_t version;  // kGdcmApiVersion
    Scanned (*scan)(const ScanRequest&, const std::function<void(uint32_t)>& progress);
    void (*scanOne)(const fs::path& file);  // the scanner alone, on one file
    void (*decode)(const DecodeRequest&, std::span<std::byte> dst,
                   const std::function<void(uint32_t)>& progress);
};
inline constexpr uint32_t kGdcmApiVersion = 1;

}  // namespace voxwall::io::dicom

/// The module's one entry point (dlsym).
extern "C" const voxwall::io::dicom::GdcmApi* voxwall_gdcm_api();
