#include "voxwall/store/Manifest.h"

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/OctantPath.h"

namespace voxwall::store {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json vecJson(Vec3i v) {
    return json::array({v.x, v.y, v.z});
}

Vec3i vecFrom(const json& j, const char* key, const fs::path& where) {
    const json& a = j.at(key);
    if (!a.is_array() || a.size() != 3)
        fail<FormatError>(where, "'{}' must be an array of 3 integers", key);
    return {a[0].get<int64_t>(), a[1].get<int64_t>(), a[2].get<int64_t>()};
}

}  // namespace

Box3i Manifest::brickBox(Vec3i idx) const {
    const Vec3i lo{idx.x * brickSize.x, idx.y * brickSize.y, idx.z * brickSize.z};
    return intersect({lo, lo + brickSize}, volumeBox());
}

uint64_t Manifest::bytesStored() const {
    uint64_t n = 0;
    for (const auto& b : bricks) n += b.fileBytes();
    return n;
}

uint64_t Manifest::bytesForLevel(int level) const {
    uint64_t n = 0;
    for (const auto& b : bricks) n += b.prefixBytes.at(size_t(level));
    return n;
}

json Manifest::toJson() const {
    json j;
    j["format"] = "voxwall-store";
    j["format_version"] = formatVersion;
    j["dims"] = vecJson(dims);
    j["sample_type"] = std::string(sampleTypeName(sampleType));
    j["spacing"] = spacing;
    j["depth"] = depth;
    j["levels"] = levels;
    j["brick_size"] = vecJson(brickSize);
    j["background"] = background;
    j["threshold"] = threshold;
    j["max_error"] = maxError;
    json m;
    m["slope"] = mapping.slope;
    m["intercept"] = mapping.intercept;
    m["original_type"] = mapping.originalType;
    if (mapping.window) m["window"] = *mapping.window;
    j["value_mapping"] = m;
    j["source"] = source;
    json arr = json::array();
    for (const auto& b : bricks) {
        arr.push_back({{"path", b.path},
                       {"min", b.minValue},
                       {"max", b.maxValue},
                       {"prefix_bytes", b.prefixBytes}});
    }
    j["bricks"] = std::move(arr);
    return j;
}

Manifest Manifest::fromJson(const json& j, const fs::path& where) {
    Manifest m;
    try {
        if (j.value("format", "") != "voxwall-store")
            fail<FormatError>(where, "not a voxwall store manifest");
        m.formatVersion = j.at("format_version").get<int>();
        if (m.formatVersion != kFormatVersion)
            fail<FormatError>(where,
                              "store format version {} is not supported (this voxwall reads {})",
                              m.formatVersion, kFormatVersion);
        m.dims = vecFrom(j, "dims", where);
        const auto t = parseSampleType(j.at("sample_type").get<std::string>());
        if (!t) fail<FormatError>(where, "unknown sample_type");
        m.sampleType = *t;
        m.spacing = j.at("spacing").get<std::array<double, 3>>();
        m.depth = j.at("depth").get<int>();
        m.levels = j.at("levels").get<int>();
        m.brickSize = vecFrom(j, "brick_size", where);
        m.background = j.value("background", 0u);
        m.threshold = j.value("threshold", 0u);
        m.maxError = j.value("max_error", 0u);
        if (j.contains("value_mapping")) {
            const auto& vm = j["value_mapping"];
            m.mapping.slope = vm.value("slope", 1.0);
            m.mapping.intercept = vm.value("intercept", 0.0);
            m.mapping.originalType = vm.value("original_type", "");
            if (vm.contains("window")) m.mapping.window = vm["window"].get<std::array<double, 2>>();
        }
        m.source = j.value("source", json::object());
        if (m.dims.x <= 0 || m.dims.y <= 0 || m.dims.z <= 0 || m.depth < 0 || m.depth > 12 ||
            m.levels < 0 || m.levels > 12)
            fail<FormatError>(where, "dims, depth or levels out of range");
        if (brickSizeFor(m.dims, m.depth, m.levels) != m.brickSize)
            fail<FormatError>(where, "brick_size {} disagrees with dims, depth and levels",
                              toString(m.brickSize));
        for (const auto& jb : j.at("bricks")) {
            BrickRecord b;
            b.path = jb.at("path").get<std::string>();
            const auto idx = octantIndex(b.path, m.depth);
            if (!idx) fail<FormatError>(where, "bad brick path '{}' for depth {}", b.path, m.depth);
            b.index = *idx;
            b.box = m.brickBox(b.index);
            b.minValue = jb.at("min").get<uint32_t>();
            b.maxValue = jb.at("max").get<uint32_t>();
            b.prefixBytes = jb.at("prefix_bytes").get<std::vector<uint64_t>>();
            if (b.prefixBytes.size() != size_t(m.levels + 1) || b.box.empty())
                fail<FormatError>(where, "brick '{}' has a bad record", b.path);
            m.bricks.push_back(std::move(b));
        }
    } catch (const json::exception& e) {
        fail<FormatError>(where, "malformed manifest: {}", e.what());
    }
    return m;
}

Manifest Manifest::load(const fs::path& storeDir) {
    const fs::path file = storeDir / kManifestName;
    std::error_code ec;
    if (!fs::is_directory(storeDir, ec)) fail<IoError>(storeDir, "no such store (not a folder)");
    if (!fs::exists(file, ec))
        fail<FormatError>(storeDir, "not a complete store: {} is missing (an interrupted convert?)",
                          kManifestName);
    const std::string text = readTextFile(file);
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) fail<FormatError>(file, "manifest is not valid JSON");
    return fromJson(j, file);
}

void Manifest::saveAtomic(const fs::path& storeDir) const {
    writeFileAtomic(storeDir / kManifestName, toJson().dump(1) + "\n");
}

fs::path brickFilePath(const fs::path& storeDir, const std::string& octant) {
    return storeDir / "bricks" / (octant + ".vxb");
}

int defaultDepth(Vec3i dims) {
    // Bricks of at most 64^3 voxels (256 KiB at 8 bits): fine enough that clipping against a tile
    // keeps little outside its frustum, large enough for one sequential read and good compression.
    // Counting voxels rather than the longest edge keeps elongated volumes (a 1k x 1k x 3k stack)
    // from being cut into tens of thousands of needle-thin bricks.
    constexpr int64_t kMaxBrickVoxels = 64 * 64 * 64;
    int depth = 0;
    while (depth < 6) {
        const int64_t g = int64_t{1} << depth;
        if (ceilDiv(dims.x, g) * ceilDiv(dims.y, g) * ceilDiv(dims.z, g) <= kMaxBrickVoxels) break;
        ++depth;
    }
    return depth;
}

Vec3i brickSizeFor(Vec3i dims, int depth, int levels) {
    const int64_t g = int64_t{1} << depth, m = int64_t{1} << levels;
    auto edge = [&](int64_t d) { return ceilDiv(ceilDiv(d, g), m) * m; };
    return {edge(dims.x), edge(dims.y), edge(dims.z)};
}

}  // namespace voxwall::store
