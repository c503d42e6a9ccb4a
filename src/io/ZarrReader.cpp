// ZarrReader.cpp — Zarr v2 (.zarray/.zattrs/.zgroup) and v3 (zarr.json) arrays and OME-Zarr
// (NGFF 0.4 and 0.5) multiscales, per the Zarr v2 and v3 core specs and NGFF.
#include "voxwall/io/ZarrReader.h"

#include <blosc.h>
#include <sys/stat.h>
#include <zlib.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/core/Utf8.h"

namespace voxwall::io {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr int64_t kMaxChunksPerRow = int64_t{1} << 22;
constexpr uint64_t kMaxPaddedChunkBytes = uint64_t{64} << 20;

enum class Codec { None, Blosc, Zstd, Gzip, Zlib };

bool pathExists(const fs::path& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0;
}

// A JSON metadata file: bounded in size, nesting and value count (readJsonFile).
json readJson(const fs::path& file) {
    json j = readJsonFile(file);
    if (!j.is_object()) fail<FormatError>(file, "not a valid JSON object");
    return j;
}

const json* member(const json& j, const char* key) {
    if (!j.is_object()) return nullptr;
    const auto it = j.find(key);
    return it == j.end() || it->is_null() ? nullptr : &*it;
}

std::string stringOf(const fs::path& file, const json& j, const char* key) {
    const json* v = member(j, key);
    if (!v || !v->is_string()) fail<FormatError>(file, "'{}' missing or not a string", key);
    return v->get<std::string>();
}

std::vector<int64_t> intsOf(const fs::path& file, const json& j, const char* key, int64_t lo) {
    const json* v = member(j, key);
    if (!v || !v->is_array()) fail<FormatError>(file, "'{}' missing or not an array", key);
    if (v->size() > 32) fail<FormatError>(file, "'{}' has {} entries", key, v->size());
    std::vector<int64_t> out;
    for (const json& e : *v) {
        if (!e.is_number_integer() || e.get<int64_t>() < lo || e.get<int64_t>() > kMaxDim)
            fail<FormatError>(file, "'{}' entry {} is not an integer in {}..{}", key, e.dump(), lo,
                              kMaxDim);
        out.push_back(e.get<int64_t>());
    }
    return out;
}

std::string join(const std::vector<int64_t>& v, const char* sep) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + std::to_string(v[i]);
    return s;
}

struct DType {
    ScalarType type;
    bool bigEndian;
};

// v2 dtypes: "<u2", ">f4", "|u1", ...
DType parseV2Dtype(const fs::path& file, const json& j) {
    if (!j.is_string()) fail<FormatError>(file, "dtype {} is not supported (structured)", j.dump());
    const std::string s = j.get<std::string>();
    static const std::map<std::string, ScalarType> kTypes = {
        {"u1", ScalarType::UInt8},   {"i1", ScalarType::Int8},   {"u2", ScalarType::UInt16},
        {"i2", ScalarType::Int16},   {"u4", ScalarType::UInt32}, {"i4", ScalarType::Int32},
        {"f4", ScalarType::Float32}, {"f8", ScalarType::Float64}};
    const auto it = s.size() == 3 ? kTypes.find(s.substr(1)) : kTypes.end();
    if (it == kTypes.end() || (s[0] != '<' && s[0] != '>' && s[0] != '|'))
        fail<FormatError>(file,
                          "dtype '{}' is not supported (u1, i1, u2, i2, u4, i4, f4, f8 of either "
                          "byte order)",
                          s);
    return {it->second, s[0] == '>' && scalarBytes(it->second) > 1};
}

ScalarType parseV3Dtype(const fs::path& file, const json& j) {
    static const std::map<std::string, ScalarType> kTypes = {
        {"uint8", ScalarType::UInt8},     {"int8", ScalarType::Int8},
        {"uint16", ScalarType::UInt16},   {"int16", ScalarType::Int16},
        {"uint32", ScalarType::UInt32},   {"int32", ScalarType::Int32},
        {"float32", ScalarType::Float32}, {"float64", ScalarType::Float64}};
    const auto it = j.is_string() ? kTypes.find(j.get<std::string>()) : kTypes.end();
    if (it == kTypes.end())
        fail<FormatError>(file,
                          "data_type {} is not supported (uint8, int8, uint16, int16, uint32, "
                          "int32, float32, float64)",
                          j.dump());
    return it->second;
}

template <class T>
void putSample(std::vector<std::byte>& out, double v) {
    T t{};
    if constexpr (std::is_integral_v<T>) {
        if (std::isfinite(v))
            t = T(std::clamp(v, double(std::numeric_limits<T>::lowest()),
                             double(std::numeric_limits<T>::max())));
    } else {
        t = T(v);
    }
    out.resize(sizeof(T));
    std::memcpy(out.data(), &t, sizeof(T));
}

// One sample of the fill value, native endian. null (v2: "undefined") reads as 0.
std::vector<std::byte> parseFill(const fs::path& file, const json* j, ScalarType type) {
    std::vector<std::byte> out(scalarBytes(type), std::byte{0});
    if (!j) return out;
    double v = 0;
    if (j->is_number()) {
        v = j->get<double>();
    } else if (j->is_boolean()) {
        v = j->get<bool>() ? 1 : 0;
    } else if (j->is_string()) {
        const std::string s = j->get<std::string>();
        if (s == "NaN")
            v = std::numeric_limits<double>::quiet_NaN();
        else if (s == "Infinity")
            v = std::numeric_limits<double>::infinity();
        else if (s == "-Infinity")
            v = -std::numeric_limits<double>::infinity();
        else if (s.size() > 2 && s.size() <= 18 && s.compare(0, 2, "0x") == 0 &&
                 s.find_first_not_of("0123456789abcdefABCDEF", 2) == std::string::npos &&
                 (type == ScalarType::Float32 || type == ScalarType::Float64)) {
            // v3: the float's bits in hex.
            const uint64_t bits = std::stoull(s.substr(2), nullptr, 16);
            if (type == ScalarType::Float32) {
                const uint32_t b32 = uint32_t(bits);
                std::memcpy(out.data(), &b32, 4);
            } else {
                std::memcpy(out.data(), &bits, 8);
            }
            return out;
        } else {
            fail<FormatError>(file, "fill_value {} is not supported", j->dump());
        }
    } else {
        fail<FormatError>(file, "fill_value {} is not supported", j->dump());
    }
    withScalarType(type, [&](auto t) { putSample<decltype(t)>(out, v); });
    return out;
}

Codec parseCompressorId(const fs::path& file, const std::string& id) {
    if (id == "blosc") return Codec::Blosc;
    if (id == "zstd") return Codec::Zstd;
    if (id == "gzip") return Codec::Gzip;
    if (id == "zlib") return Codec::Zlib;
    fail<FormatError>(file, "compressor '{}' is not supported (blosc, zstd, gzip, zlib or none)",
                      id);
}

// Metres per unit of the NGFF (UDUNITS-2) length units, and a few common spellings.
}  // namespace

struct ZarrReader::Array {
    fs::path dir;
    int version = 2;
    std::vector<int64_t> shape, chunks;
    ScalarType type = ScalarType::UInt8;
    bool bigEndian = false;
    std::vector<int> order;  // stored (C-order) axis k is array axis order[k]
    Codec codec = Codec::None;
    std::string keyPrefix;  // v3 default encoding: "c/"
    std::string separator = ".";
    std::vector<std::byte> fill;
    std::vector<std::string> dimensionNames;
    int64_t chunkSamples = 0;
    uint64_t chunkBytes = 0;
    std::vector<int64_t> strides;  // in samples, of each array axis in a decoded chunk

    fs::path chunkPath(const std::vector<int64_t>& index) const {
        return dir / (keyPrefix + join(index, separator.c_str()));
    }
};

namespace {

using Array = ZarrReader::Array;

void finishArray(Array& a, const fs::path& file) {
    const size_t n = a.shape.size();
    if (n < 2 || n > 5)
        fail<FormatError>(file, "{}-dimensional array: 2 to 5 axes (t c z y x) are read", n);
    if (a.chunks.size() != n)
        fail<FormatError>(file, "chunks [{}] do not match shape [{}]", join(a.chunks, ","),
                          join(a.shape, ","));
    int64_t samples = 1;
    for (size_t d = 0; d < n; ++d) {
        if (a.shape[d] < 1) fail<FormatError>(file, "empty array (shape [{}])", join(a.shape, ","));
        const auto s = mulChecked(samples, a.chunks[d]);
        if (!s || uint64_t(*s) * scalarBytes(a.type) > ZarrReader::kMaxChunkBytes)
            fail<FormatError>(file, "chunks [{}] of {} take more than {} GiB each",
                              join(a.chunks, ","), scalarTypeName(a.type),
                              ZarrReader::kMaxChunkBytes >> 30);
        samples = *s;
    }
    a.chunkSamples = samples;
    a.chunkBytes = uint64_t(samples) * scalarBytes(a.type);
    // A chunk is decoded whole, padding beyond the array's edge included: a chunk far larger
    // than the array it tiles is memory no data needs (a 66 KB zstd chunk of [1,32768,65536]
    // over a [1,1,1] array decoded 2 GiB).
    uint64_t inside = scalarBytes(a.type);
    for (size_t d = 0; d < n; ++d) inside *= uint64_t(std::min(a.chunks[d], a.shape[d]));
    if (a.chunkBytes > kMaxPaddedChunkBytes && a.chunkBytes > 2 * inside)
        fail<FormatError>(file,
                          "chunks [{}] ({} bytes decoded) are larger than the array's shape [{}] "
                          "holds ({} bytes): a chunk beyond the array is refused above {} MiB",
                          join(a.chunks, ","), a.chunkBytes, join(a.shape, ","), inside,
                          kMaxPaddedChunkBytes >> 20);
    if (a.order.empty())
        for (size_t d = 0; d < n; ++d) a.order.push_back(int(d));
    a.strides.assign(n, 0);
    int64_t stride = 1;
    for (size_t k = n; k-- > 0;) {
        a.strides[size_t(a.order[k])] = stride;
        stride *= a.chunks[size_t(a.order[k])];
    }
}

Array readV2Array(const fs::path& dir) {
    const fs::path file = dir / ".zarray";
    if (!pathExists(file)) fail<FormatError>(file, "missing: not a Zarr v2 array");
    const json j = readJson(file);
    Array a;
    a.dir = dir;
    a.version = 2;
    const json* fmt = member(j, "zarr_format");
    if (!fmt || !fmt->is_number_integer() || fmt->get<int64_t>() != 2)
        fail<FormatError>(file, "zarr_format is not 2");
    a.shape = intsOf(file, j, "shape", 0);
    a.chunks = intsOf(file, j, "chunks", 1);
    const json* dt = member(j, "dtype");
    if (!dt) fail<FormatError>(file, "'dtype' missing");
    const DType t = parseV2Dtype(file, *dt);
    a.type = t.type;
    a.bigEndian = t.bigEndian;
    const std::string order = member(j, "order") ? stringOf(file, j, "order") : "C";
    if (order != "C" && order != "F") fail<FormatError>(file, "order '{}' is not C or F", order);
    if (order == "F")
        for (size_t d = a.shape.size(); d-- > 0;) a.order.push_back(int(d));
    if (const json* f = member(j, "filters"); f && !(f->is_array() && f->empty()))
        fail<FormatError>(file, "filters {} are not supported", f->dump());
    if (const json* c = member(j, "compressor")) {
        if (!c->is_object()) fail<FormatError>(file, "compressor is not an object");
        a.codec = parseCompressorId(file, stringOf(file, *c, "id"));
    }
    if (const json* s = member(j, "dimension_separator")) {
        if (!s->is_string() || (*s != "." && *s != "/"))
            fail<FormatError>(file, "dimension_separator {} is not '.' or '/'", s->dump());
        a.separator = s->get<std::string>();
    }
    a.fill = parseFill(file, member(j, "fill_value"), a.type);
    // xarray's convention for axis names.
    const fs::path attrs = dir / ".zattrs";
    if (pathExists(attrs)) {
        const json at = readJson(attrs);
        if (const json* names = member(at, "_ARRAY_DIMENSIONS"); names && names->is_array())
            for (const json& e : *names)
                if (e.is_string()) a.dimensionNames.push_back(e.get<std::string>());
    }
    finishArray(a, file);
    return a;
}

Array readV3Array(const fs::path& dir, const json& j, const fs::path& file) {
    Array a;
    a.dir = dir;
    a.version = 3;
    a.shape = intsOf(file, j, "shape", 0);
    a.type = parseV3Dtype(file, j.value("data_type", json()));
    const json* grid = member(j, "chunk_grid");
    if (!grid || stringOf(file, *grid, "name") != "regular")
        fail<FormatError>(file, "chunk_grid is not 'regular'");
    const json* gridConf = member(*grid, "configuration");
    if (!gridConf) fail<FormatError>(file, "chunk_grid has no configuration");
    a.chunks = intsOf(file, *gridConf, "chunk_shape", 1);
    a.keyPrefix = "c/";
    a.separator = "/";
    if (const json* enc = member(j, "chunk_key_encoding")) {
        const std::string name = stringOf(file, *enc, "name");
        if (name != "default" && name != "v2")
            fail<FormatError>(file, "chunk_key_encoding '{}' is not supported", name);
        a.keyPrefix = name == "default" ? "c/" : "";
        a.separator = name == "default" ? "/" : ".";
        if (const json* conf = member(*enc, "configuration"); conf && member(*conf, "separator")) {
            const std::string sep = stringOf(file, *conf, "separator");
            if (sep != "." && sep != "/")
                fail<FormatError>(file, "chunk key separator '{}' is not '.' or '/'", sep);
            a.separator = sep;
        }
        if (name == "default") a.keyPrefix = "c" + a.separator;
    }
    const json* codecs = member(j, "codecs");
    if (!codecs || !codecs->is_array()) fail<FormatError>(file, "'codecs' missing");
    // array -> array (transpose), then array -> bytes (bytes), then bytes -> bytes (one codec).
    int stage = 0;
    for (const json& c : *codecs) {
        const std::string name = stringOf(file, c, "name");
        const json* conf = member(c, "configuration");
        if (name == "transpose" && stage == 0) {
            if (!a.order.empty()) fail<FormatError>(file, "more than one transpose codec");
            const json* ord = conf ? member(*conf, "order") : nullptr;
            if (!ord || !ord->is_array() || ord->size() != a.shape.size())
                fail<FormatError>(file, "transpose order must list the {} axes", a.shape.size());
            std::set<int> seen;
            for (const json& e : *ord) {
                if (!e.is_number_integer() || e.get<int64_t>() < 0 ||
                    e.get<int64_t>() >= int64_t(a.shape.size()) ||
                    !seen.insert(e.get<int>()).second)
                    fail<FormatError>(file, "transpose order {} is not a permutation", ord->dump());
                a.order.push_back(e.get<int>());
            }
        } else if (name == "bytes" && stage == 0) {
            stage = 1;
            const std::string endian =
                conf && member(*conf, "endian") ? stringOf(file, *conf, "endian") : "little";
            if (endian != "little" && endian != "big")
                fail<FormatError>(file, "bytes endian '{}' is not little or big", endian);
            a.bigEndian = endian == "big" && scalarBytes(a.type) > 1;
        } else if (stage == 1 && (name == "blosc" || name == "zstd" || name == "gzip")) {
            stage = 2;
            a.codec = parseCompressorId(file, name);
        } else if (name == "sharding_indexed") {
            fail<FormatError>(file, "sharded arrays (sharding_indexed) are not supported");
        } else {
            fail<FormatError>(file,
                              "codec '{}' {} is not supported (transpose, bytes, then one of "
                              "blosc, zstd, gzip)",
                              name, stage == 0 ? "before 'bytes'" : "here");
        }
    }
    if (stage == 0) fail<FormatError>(file, "codecs lack the 'bytes' codec");
    a.fill = parseFill(file, member(j, "fill_value"), a.type);
    if (const json* names = member(j, "dimension_names"); names && names->is_array())
        for (const json& e : *names)
            a.dimensionNames.push_back(e.is_string() ? e.get<std::string>() : "");
    finishArray(a, file);
    return a;
}

// A dataset path from the multiscale: relative, inside the group.
fs::path datasetDir(const fs::path& group, const fs::path& file, const std::string& path) {
    const fs::path p(path);
    if (path.empty() || p.is_absolute())
        fail<FormatError>(file, "dataset path '{}' is not a relative path", path);
    for (const auto& part : p)
        if (part == "..") fail<FormatError>(file, "dataset path '{}' leaves the group", path);
    return group / p;
}

// The product of the 'scale' transforms of a coordinateTransformations list.
void applyScale(const fs::path& file, const json* transforms, std::vector<double>& scale) {
    if (!transforms) return;
    if (!transforms->is_array()) fail<FormatError>(file, "coordinateTransformations is not a list");
    for (const json& t : *transforms) {
        if (stringOf(file, t, "type") != "scale") continue;
        const json* s = member(t, "scale");
        if (!s) fail<FormatError>(file, "a scale transform by 'path' is not supported");
        if (!s->is_array() || s->size() != scale.size())
            fail<FormatError>(file, "scale {} does not have {} entries", s->dump(), scale.size());
        for (size_t i = 0; i < scale.size(); ++i) {
            if (!(*s)[i].is_number()) fail<FormatError>(file, "scale {} is not numbers", s->dump());
            scale[i] *= (*s)[i].get<double>();
        }
    }
}

// OME's omero.channels: label and color ("RRGGBB" hex) of each channel, where given.
std::vector<ChannelInfo> channelInfos(const json& omero, const std::vector<int>& chosen,
                                      int64_t available) {
    if (available == 1 && chosen.size() == 1 && !member(omero, "channels"))
        return {ChannelInfo{"grey"}};
    const auto defaults =
        defaultChannels(int(chosen.size()),
                        chosen.size() > 1 ? Interpretation::Multichannel : Interpretation::Grey);
    std::vector<ChannelInfo> out;
    const json* list = member(omero, "channels");
    for (size_t k = 0; k < chosen.size(); ++k) {
        ChannelInfo ch = defaults[k];
        if (chosen.size() > 1 || available > 1) ch.name = fmt::format("ch{}", chosen[k]);
        if (list && list->is_array() && size_t(chosen[k]) < list->size()) {
            const json& c = (*list)[size_t(chosen[k])];
            if (const json* label = member(c, "label");
                label && label->is_string() && !label->get<std::string>().empty())
                ch.name = std::string(utf8Prefix(label->get<std::string>(), 256));
            if (const json* colour = member(c, "color"); colour && colour->is_string()) {
                const std::string hex = colour->get<std::string>();
                if (hex.size() == 6 &&
                    hex.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos) {
                    const unsigned long v = std::stoul(hex, nullptr, 16);
                    ch.colour = {uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)};
                }
            }
        }
        out.push_back(std::move(ch));
    }
    return out;
}

// The folder a Zarr input names (the input, or the folder of a .zarray/.zattrs/.zgroup/
// zarr.json given instead); IoError for URLs and for anything that is not a folder.
fs::path zarrFolder(const fs::path& input) {
    if (ZarrReader::isUrl(input.string()))
        fail<IoError>(input,
                      "only local folders are read (no http, s3 or gs client): download the "
                      "Zarr folder first");
    fs::path dir = input;
    const std::string fname = input.filename().string();
    if (fname == ".zarray" || fname == ".zattrs" || fname == ".zgroup" || fname == "zarr.json")
        dir = input.parent_path();
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        fail<IoError>(input, "not a folder (a Zarr array or group is a folder)");
    return dir;
}

// What the folder holds: an array, or an OME-Zarr group's first multiscale (and its omero
// channel descriptions) from attrsFile.
struct ZarrNode {
    std::optional<ZarrReader::Array> array;
    json multiscale;
    json omero;
    fs::path attrsFile;  // empty for a plain array
};

// The multiscales list of a group's attributes: its first entry into node.
void takeMultiscale(ZarrNode& node, const json* multiscales, const fs::path& file) {
    if (!multiscales->is_array() || multiscales->empty())
        fail<FormatError>(file, "multiscales is not a non-empty list");
    node.multiscale = (*multiscales)[0];
    node.attrsFile = file;
}

ZarrNode findNode(const fs::path& dir) {
    ZarrNode node;
    const fs::path v3file = dir / "zarr.json";
    if (pathExists(v3file)) {
        const json j = readJson(v3file);
        const json* fmt = member(j, "zarr_format");
        if (!fmt || !fmt->is_number_integer() || fmt->get<int64_t>() != 3)
            fail<FormatError>(v3file, "zarr_format is not 3");
        const std::string type = stringOf(v3file, j, "node_type");
        if (type == "array") {
            node.array = readV3Array(dir, j, v3file);
            return node;
        }
        if (type != "group")
            fail<FormatError>(v3file, "node_type '{}' is not array or group", type);
        const json* attrs = member(j, "attributes");
        const json* ome = attrs ? member(*attrs, "ome") : nullptr;
        const json* holder = ome ? ome : attrs;
        const json* m = holder ? member(*holder, "multiscales") : nullptr;
        if (!m)
            fail<FormatError>(v3file,
                              "a Zarr group without OME-Zarr multiscales: give the folder of "
                              "one of its arrays");
        takeMultiscale(node, m, v3file);
        if (const json* o = member(*holder, "omero")) node.omero = *o;
        return node;
    }
    if (pathExists(dir / ".zarray")) {
        node.array = readV2Array(dir);
        return node;
    }
    if (!pathExists(dir / ".zgroup"))
        fail<FormatError>(dir / ".zarray",
                          "missing: not a Zarr folder (no .zarray, .zgroup or zarr.json)");
    const fs::path attrsFile = dir / ".zattrs";
    if (!pathExists(attrsFile))
        fail<FormatError>(attrsFile,
                          "missing: a Zarr group without OME-Zarr multiscales (give the "
                          "folder of one of its arrays)");
    const json attrs = readJson(attrsFile);
    const json* m = member(attrs, "multiscales");
    if (!m)
        fail<FormatError>(attrsFile,
                          "no OME-Zarr multiscales: give the folder of one of the group's "
                          "arrays");
    takeMultiscale(node, m, attrsFile);
    if (const json* o = member(attrs, "omero")) node.omero = *o;
    return node;
}

// The axes of the array read: names, NGFF types and units (empty where not given), and the
// scale per axis (empty for a plain array: no spacing).
struct ZarrAxes {
    std::vector<std::string> names, types, units;
    std::vector<double> scale;
};

// The multiscale's axes (NGFF 0.3 names, or 0.4+ objects) for an array of n dimensions.
void readAxes(const ZarrNode& node, size_t n, ZarrAxes& axes) {
    const json* list = member(node.multiscale, "axes");
    if (!list) return;
    if (!list->is_array() || list->size() != n)
        fail<FormatError>(node.attrsFile, "multiscales axes {} do not match the {} dimensions",
                          list->dump(), n);
    for (const json& ax : *list) {
        if (ax.is_string()) {  // NGFF 0.3
            axes.names.push_back(ax.get<std::string>());
            axes.types.emplace_back();
            axes.units.emplace_back();
            continue;
        }
        if (!ax.is_object())
            fail<FormatError>(node.attrsFile, "axis {} is not an object", ax.dump());
        auto text = [&](const char* key) {
            const json* v = member(ax, key);
            return v && v->is_string() ? v->get<std::string>() : std::string();
        };
        axes.names.push_back(text("name"));
        axes.types.push_back(text("type"));
        axes.units.push_back(text("unit"));
    }
}

// The array to read: the folder's own, or the multiscale level `scaleLevel` names (0: the
// finest) with its axes and scale; ValueError when the level does not exist.
ZarrReader::Array openLevel(ZarrNode& node, const fs::path& dir, std::optional<int> scaleLevel,
                            ZarrAxes& axes) {
    if (node.array) {
        if (scaleLevel && *scaleLevel != 0)
            fail<ValueError>(dir, "`scaleLevel` {}: a plain Zarr array has one level (0)",
                             *scaleLevel);
        axes.names = node.array->dimensionNames;
        return std::move(*node.array);
    }
    const fs::path& attrsFile = node.attrsFile;
    const json* datasets = member(node.multiscale, "datasets");
    if (!datasets || !datasets->is_array() || datasets->empty())
        fail<FormatError>(attrsFile, "multiscales[0].datasets is not a non-empty list");
    const int levels = int(std::min<size_t>(datasets->size(), 1000));
    const int level = scaleLevel.value_or(0);
    if (level < 0 || level >= levels)
        fail<ValueError>(dir,
                         "`scaleLevel` {} out of range: the multiscale has {} level(s) "
                         "(0..{})",
                         level, levels, levels - 1);
    const json& ds = (*datasets)[size_t(level)];
    const fs::path adir = datasetDir(dir, attrsFile, stringOf(attrsFile, ds, "path"));
    const fs::path v3a = adir / "zarr.json";
    std::optional<ZarrReader::Array> array;
    if (pathExists(v3a)) {
        const json j = readJson(v3a);
        if (!member(j, "node_type") || stringOf(v3a, j, "node_type") != "array")
            fail<FormatError>(v3a, "node_type is not 'array'");
        array = readV3Array(adir, j, v3a);
    } else {
        array = readV2Array(adir);  // names adir/.zarray when missing
    }
    const size_t n = array->shape.size();
    readAxes(node, n, axes);
    axes.scale.assign(n, 1.0);
    applyScale(attrsFile, member(ds, "coordinateTransformations"), axes.scale);
    applyScale(attrsFile, member(node.multiscale, "coordinateTransformations"), axes.scale);
    return std::move(*array);
}

// The array axis of each role t, c, z, y, x (-1: none): by name (t c z y x), else by NGFF type,
// else by rank. `file` is named in errors.
std::array<int, 5> axisRoles(const ZarrAxes& axes, size_t n, const fs::path& file) {
    std::vector<int> roles(n, -1);  // 0 t, 1 c, 2 z, 3 y, 4 x
    const std::string kRoles = "tczyx";
    bool named = axes.names.size() == n;
    if (named) {
        std::vector<size_t> space;
        for (size_t d = 0; d < n; ++d) {
            std::string s = axes.names[d];
            std::transform(s.begin(), s.end(), s.begin(),
                           [](unsigned char c) { return char(std::tolower(c)); });
            const std::string type = d < axes.types.size() ? axes.types[d] : "";
            if (s.size() == 1 && kRoles.find(s[0]) != std::string::npos)
                roles[d] = int(kRoles.find(s[0]));
            else if (type == "time")
                roles[d] = 0;
            else if (type == "channel")
                roles[d] = 1;
            else if (type == "space")
                space.push_back(d);
            else
                named = false;
        }
        // Unnamed spatial axes are z, y, x from the last.
        for (size_t k = 0; k < space.size(); ++k)
            if (space.size() <= 3) roles[space[k]] = int(5 - space.size() + k);
    }
    if (!named || std::count(roles.begin(), roles.end(), -1) > 0) {
        static const char* kByRank[] = {"", "", "yx", "zyx", "czyx", "tczyx"};
        if (!axes.names.empty() && axes.names.size() == n && !named) {
            std::string list;
            for (const auto& s : axes.names) list += (list.empty() ? "" : ",") + s;
            fail<FormatError>(file, "axes [{}] are not t, c, z, y, x", list);
        }
        for (size_t d = 0; d < n; ++d) roles[d] = int(kRoles.find(kByRank[n][d]));
    }
    std::array<int, 5> dimOf{-1, -1, -1, -1, -1};
    for (size_t d = 0; d < n; ++d) {
        if (dimOf[size_t(roles[d])] >= 0)
            fail<FormatError>(file, "axis '{}' appears twice", kRoles[size_t(roles[d])]);
        dimOf[size_t(roles[d])] = int(d);
    }
    if (dimOf[3] < 0 || dimOf[4] < 0) fail<FormatError>(file, "axes lack y or x");
    return dimOf;
}

// The spacing x, y, z in mm from the scale and the axes' length units (the default where the
// array has no scale).
void applySpacing(const ZarrAxes& axes, const std::array<int, 5>& dimOf, const fs::path& file,
                  SourceInfo& info) {
    if (axes.scale.empty()) return;
    for (int k = 0; k < 3; ++k) {
        const int d = dimOf[size_t(4 - k)];
        if (d < 0) continue;
        // 0, NaN and infinities are refused, a negative scale is its magnitude (said).
        double s = statedSize(file, "scale", "xyz"[k], axes.scale[size_t(d)]);
        const std::string unit = size_t(d) < axes.units.size() ? axes.units[size_t(d)] : "";
        if (!unit.empty()) {
            const auto mm = lengthUnitMm(unit);
            if (!mm) fail<FormatError>(file, "axis unit '{}' is not a length unit", unit);
            s *= *mm;
        }
        info.spacing[size_t(k)] = s;
    }
}

}  // namespace

bool ZarrReader::isUrl(const std::string& input) {
    for (const char* scheme : {"http://", "https://", "s3://", "gs://"})
        if (input.size() >= std::strlen(scheme) &&
            std::equal(scheme, scheme + std::strlen(scheme), input.begin(), [](char a, char b) {
                return a == std::tolower(static_cast<unsigned char>(b));
            }))
            return true;
    return false;
}

bool ZarrReader::looksLike(const fs::path& path) {
    std::string name = path.filename().string();
    if (name == ".zarray" || name == ".zgroup" || name == "zarr.json") return true;
    if (name.empty()) name = path.parent_path().filename().string();
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (name.size() > 5 && name.compare(name.size() - 5, 5, ".zarr") == 0) return true;
    return pathExists(path / ".zarray") || pathExists(path / ".zgroup") ||
           pathExists(path / "zarr.json");
}

ZarrReader::~ZarrReader() = default;

// Find the node, open the array of the level read, give its axes their roles, then check the
// grid, choose the time point and the channels, and take the spacing.
ZarrReader::ZarrReader(const fs::path& input, const ReaderOptions& options) : mPath(input) {
    const fs::path dir = zarrFolder(input);
    mPath = dir;
    ZarrNode node = findNode(dir);
    mInfo.format = node.array ? "zarr" : "ome-zarr";
    ZarrAxes axes;
    mArray = std::make_unique<Array>(openLevel(node, dir, options.scaleLevel, axes));
    const Array& a = *mArray;
    const fs::path arrayFile = a.dir / (a.version == 3 ? "zarr.json" : ".zarray");
    const fs::path& axesFile = node.attrsFile.empty() ? arrayFile : node.attrsFile;
    mDimOf = axisRoles(axes, a.shape.size(), axesFile);
    auto extent = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? 1 : a.shape[size_t(d)];
    };
    mInfo.dims = {extent(4), extent(3), extent(2)};
    mInfo.type = a.type;
    checkDims(arrayFile, mInfo.dims, "shape (x, y, z)");
    // Chunk counts fit in int64: every axis is at most kMaxDim and there are at most 5.
    int64_t rowChunks = 1;
    for (const int role : {3, 4}) {
        const size_t d = size_t(mDimOf[size_t(role)]);
        rowChunks *= (a.shape[d] + a.chunks[d] - 1) / a.chunks[d];
        if (rowChunks > kMaxChunksPerRow)
            fail<FormatError>(arrayFile,
                              "chunks [{}] make more than {} chunks per z-row of shape [{}]",
                              join(a.chunks, ","), kMaxChunksPerRow, join(a.shape, ","));
    }

    const int64_t times = extent(0);
    if (options.time) {
        if (*options.time < 0 || *options.time >= times)
            fail<ValueError>(dir, "`time` {} out of range: the array has {} time point(s) (0..{})",
                             *options.time, times, times - 1);
        mTime = *options.time;
    } else if (times > 1) {
        fail<FormatError>(dir, "{} time points: choose one with `time` T (0..{})", times,
                          times - 1);
    }
    const int64_t channels = extent(1);
    if (options.channels.empty() && channels > kMaxChannels)
        fail<FormatError>(dir,
                          "{} channels (at most {} are read): choose some with `channels` K[,K...]",
                          channels, kMaxChannels);
    mChannels = selectChannels(dir, options, int(channels));
    if (mChannels.size() > size_t(kMaxChannels))
        fail<ValueError>(dir, "{} channels chosen (at most {})", mChannels.size(), kMaxChannels);
    mInfo.channels = channelInfos(node.omero, mChannels, channels);
    mInfo.interpretation =
        mChannels.size() > 1 ? Interpretation::Multichannel : Interpretation::Grey;

    applySpacing(axes, mDimOf, node.attrsFile, mInfo);
    const uint64_t voxelBytes = scalarBytes(a.type) * mChannels.size();
    checkSliceFits(arrayFile, mInfo.sliceSamples() * voxelBytes,
                   fmt::format("{}x{}x{} {}", mInfo.dims.x, mInfo.dims.y, mChannels.size(),
                               scalarTypeName(a.type)));
    listChunks();
}

namespace {

// A chunk index component: decimal digits of a value below `limit`; -1 otherwise.
int64_t chunkIndexOf(std::string_view s, int64_t limit) {
    if (s.empty() || s.size() > 10) return -1;
    int64_t v = 0;
    for (const char ch : s) {
        if (ch < '0' || ch > '9') return -1;
        v = v * 10 + (ch - '0');
    }
    return v < limit ? v : -1;
}

}  // namespace

void ZarrReader::listChunks() {
    const Array& a = *mArray;
    const size_t n = a.shape.size();
    std::vector<int64_t> grid(n);
    for (size_t d = 0; d < n; ++d) grid[d] = (a.shape[d] + a.chunks[d] - 1) / a.chunks[d];
    auto gridOf = [&](int role) {
        return mDimOf[size_t(role)] < 0 ? 1 : grid[size_t(mDimOf[size_t(role)])];
    };
    auto chunkOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{1} : a.chunks[size_t(d)];
    };
    mGridX = gridOf(4);
    mGridY = gridOf(3);
    mGridZ = gridOf(2);
    const int64_t cc = chunkOf(1), tChunk = mTime / chunkOf(0);
    for (const int c : mChannels)
        if (std::find(mCChunks.begin(), mCChunks.end(), c / cc) == mCChunks.end())
            mCChunks.push_back(c / cc);
    const char sep = a.separator[0];
    std::vector<int64_t> idx(n);
    // One key (relative to the array's folder, '/' between folders): a present chunk when it
    // is the prefix and n indices in the grid, of the time point and channels read.
    auto consider = [&](std::string_view key) {
        if (key.substr(0, a.keyPrefix.size()) != a.keyPrefix) return;
        key.remove_prefix(a.keyPrefix.size());
        for (size_t d = 0; d < n; ++d) {
            const size_t end = d + 1 < n ? key.find(sep) : key.size();
            if (end == std::string_view::npos) return;
            idx[d] = chunkIndexOf(key.substr(0, end), grid[d]);
            if (idx[d] < 0) return;
            key.remove_prefix(std::min(key.size(), end + 1));
        }
        if (!key.empty()) return;
        auto at = [&](int role) {
            return mDimOf[size_t(role)] < 0 ? 0 : idx[size_t(mDimOf[size_t(role)])];
        };
        if (at(0) != tChunk) return;
        const int64_t ci = at(1);
        const auto slot = std::find(mCChunks.begin(), mCChunks.end(), ci);
        if (slot == mCChunks.end()) return;
        const uint64_t packed =
            (uint64_t(slot - mCChunks.begin()) * uint64_t(mGridY) + uint64_t(at(3))) *
                uint64_t(mGridX) +
            uint64_t(at(4));
        mPresent.emplace_back(at(2), packed);
    };
    // Flat keys ("0.0.0", "c.0.0.0") are names in the folder; nested ones ("0/0/0", "c/0/0/0")
    // are that many folders deep.
    const size_t levels = sep == '/' ? n + (a.keyPrefix.empty() ? 0 : 1) : 1;
    auto walk = [&](auto&& self, const fs::path& dir, const std::string& rel,
                    size_t level) -> void {
        std::error_code ec;
        fs::directory_iterator it(dir, ec), end;
        if (ec) {
            if (level == 0) fail<IoError>(dir, "cannot list the chunks: {}", ec.message());
            return;  // a chunk key that is no folder: not a chunk of this grid
        }
        for (; it != end; it.increment(ec)) {
            const std::string name = it->path().filename().string();
            if (level + 1 < levels) {
                if (name.empty() || name[0] == '.' || !it->is_directory(ec)) continue;
                self(self, it->path(), rel + name + "/", level + 1);
            } else {
                consider(rel + name);
            }
        }
        if (ec) fail<IoError>(dir, "cannot list the chunks: {}", ec.message());
    };
    walk(walk, a.dir, "", 0);
    std::sort(mPresent.begin(), mPresent.end());
}

bool ZarrReader::anyPresent(int64_t row, uint64_t lo, uint64_t hi) const {
    const auto it = std::lower_bound(mPresent.begin(), mPresent.end(), std::pair{row, lo});
    return it != mPresent.end() && it->first == row && it->second <= hi;
}

std::optional<double> ZarrReader::knownValue(const Box3i& box) const {
    const Array& a = *mArray;
    if (box.empty()) return std::nullopt;
    auto chunkOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{1} : a.chunks[size_t(d)];
    };
    const int64_t cz = chunkOf(2), cy = chunkOf(3), cx = chunkOf(4);
    const int64_t z0 = box.lo.z / cz, z1 = (box.hi.z - 1) / cz;
    const int64_t y0 = box.lo.y / cy, y1 = (box.hi.y - 1) / cy;
    const int64_t x0 = box.lo.x / cx, x1 = (box.hi.x - 1) / cx;
    const auto first =
        std::lower_bound(mPresent.begin(), mPresent.end(), std::pair{z0, uint64_t{0}});
    const auto last =
        std::lower_bound(mPresent.begin(), mPresent.end(), std::pair{z1 + 1, uint64_t{0}});
    const uint64_t nc = mCChunks.size();
    // Whichever costs less: every present chunk of these rows, or a search per row of chunks.
    const uint64_t searches = uint64_t(z1 - z0 + 1) * uint64_t(y1 - y0 + 1) * nc;
    if (uint64_t(last - first) <= searches) {
        for (auto it = first; it != last; ++it) {
            const uint64_t x = it->second % uint64_t(mGridX);
            const uint64_t y = (it->second / uint64_t(mGridX)) % uint64_t(mGridY);
            if (int64_t(x) >= x0 && int64_t(x) <= x1 && int64_t(y) >= y0 && int64_t(y) <= y1)
                return std::nullopt;
        }
    } else {
        for (uint64_t c = 0; c < nc; ++c)
            for (int64_t z = z0; z <= z1; ++z)
                for (int64_t y = y0; y <= y1; ++y) {
                    const uint64_t row = (c * uint64_t(mGridY) + uint64_t(y)) * uint64_t(mGridX);
                    if (anyPresent(z, row + uint64_t(x0), row + uint64_t(x1))) return std::nullopt;
                }
    }
    return sampleAsDouble(a.type, a.fill.data());
}

void ZarrReader::decodeChunk(const std::vector<int64_t>& index, LazyBuffer& out, bool& present) {
    const Array& a = *mArray;
    const fs::path file = a.chunkPath(index);
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) {
        if (errno != ENOENT && errno != ENOTDIR)
            fail<IoError>(file, "cannot open chunk: {}", std::strerror(errno));
        present = false;
        if (&out != &mChunk) out.resize(0);
        return;
    }
    present = true;
    ++mChunkFilesOpened;
    const InputFile in(file);  // regular files only
    const uint64_t want = a.chunkBytes;
    // No codec makes a chunk much larger than its data (blosc and zstd add a header, deflate
    // stored blocks 5 bytes per 64 KiB).
    const uint64_t most = a.codec == Codec::None ? want : want + want / 16 + 65536;
    if (in.size() > most || (a.codec == Codec::None && in.size() != want))
        fail<FormatError>(file, "chunk file of {} bytes; a chunk of [{}] {} is {} bytes{}",
                          in.size(), join(a.chunks, ","), scalarTypeName(a.type), want,
                          a.codec == Codec::None ? "" : " before compression");
    out.resize(size_t(want));
    if (a.codec == Codec::None) {
        in.readAt(0, out.span());
    } else {
        mFile.resize(size_t(in.size()));
        in.readAt(0, mFile);
        const std::byte* src = mFile.data();
        const size_t srcSize = mFile.size();
        switch (a.codec) {
            case Codec::Blosc: {
                size_t nbytes = 0;
                if (srcSize < BLOSC_MIN_HEADER_LENGTH ||
                    blosc_cbuffer_validate(src, srcSize, &nbytes) != 0)
                    fail<FormatError>(file, "corrupt blosc chunk (bad header or truncated)");
                if (nbytes != want)
                    fail<FormatError>(file, "blosc chunk decompresses to {} bytes, expected {}",
                                      nbytes, want);
                const int got = blosc_decompress_ctx(src, out.data(), out.size(), 1);
                if (got < 0 || uint64_t(got) != want)
                    fail<FormatError>(file, "corrupt blosc chunk (decompression failed)");
                break;
            }
            case Codec::Zstd: {
                const unsigned long long size = ZSTD_getFrameContentSize(src, srcSize);
                if (size == ZSTD_CONTENTSIZE_ERROR)
                    fail<FormatError>(file, "corrupt zstd chunk (not a zstd frame)");
                if (size != ZSTD_CONTENTSIZE_UNKNOWN && size != want)
                    fail<FormatError>(file, "zstd chunk decompresses to {} bytes, expected {}",
                                      size, want);
                const size_t got = ZSTD_decompress(out.data(), out.size(), src, srcSize);
                if (ZSTD_isError(got))
                    fail<FormatError>(file, "corrupt zstd chunk: {}{}", ZSTD_getErrorName(got),
                                      ZSTD_getErrorCode(got) == ZSTD_error_dstSize_tooSmall
                                          ? fmt::format(" (more than {} bytes)", want)
                                          : "");
                if (got != want)
                    fail<FormatError>(file, "zstd chunk decompresses to {} bytes, expected {}", got,
                                      want);
                break;
            }
            case Codec::Gzip:
            case Codec::Zlib: {
                z_stream zs{};
                if (inflateInit2(&zs, 15 + 32) != Z_OK)  // zlib or gzip header, detected
                    fail<FormatError>(file, "zlib: cannot start inflate");
                zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(src));
                zs.avail_in = uInt(srcSize);
                zs.next_out = reinterpret_cast<Bytef*>(out.data());
                zs.avail_out = uInt(out.size());
                int rc = inflate(&zs, Z_FINISH);
                uint64_t total = zs.total_out;
                bool more = false;
                if (rc == Z_BUF_ERROR && zs.avail_out == 0) {  // output full, stream not ended
                    Bytef extra[1];
                    zs.next_out = extra;
                    zs.avail_out = 1;
                    rc = inflate(&zs, Z_FINISH);
                    more = zs.avail_out == 0;
                }
                inflateEnd(&zs);
                if (more)
                    fail<FormatError>(file, "{} chunk decompresses to more than {} bytes",
                                      a.codec == Codec::Gzip ? "gzip" : "zlib", want);
                if (rc != Z_STREAM_END)
                    fail<FormatError>(file, "corrupt or truncated {} chunk ({} of {} bytes)",
                                      a.codec == Codec::Gzip ? "gzip" : "zlib", total, want);
                if (total != want)
                    fail<FormatError>(file, "{} chunk decompresses to {} bytes, expected {}",
                                      a.codec == Codec::Gzip ? "gzip" : "zlib", total, want);
                break;
            }
            case Codec::None:
                break;
        }
    }
    if (a.bigEndian) byteSwap(out.span(), scalarBytes(a.type));
}

namespace {

// Copies rows of `n` samples of `Bytes` bytes from src (stride `srcStride` samples) to dst
// (stride `dstStride` samples).
template <size_t Bytes>
void copyRun(std::byte* dst, int64_t dstStride, const std::byte* src, int64_t srcStride,
             int64_t n) {
    if (dstStride == 1 && srcStride == 1) {
        std::memcpy(dst, src, size_t(n) * Bytes);
        return;
    }
    for (int64_t i = 0; i < n; ++i)
        std::memcpy(dst + i * dstStride * int64_t(Bytes), src + i * srcStride * int64_t(Bytes),
                    Bytes);
}

}  // namespace

void ZarrReader::copyChunk(const std::vector<int64_t>& index, const std::byte* chunk,
                           const Box3i& box, std::span<std::byte> dst) {
    const Array& a = *mArray;
    const size_t bytes = scalarBytes(a.type);
    auto originOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{0} : index[size_t(d)] * a.chunks[size_t(d)];
    };
    auto chunkOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{1} : a.chunks[size_t(d)];
    };
    auto strideOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{0} : a.strides[size_t(d)];
    };
    // The part of the chunk inside `box` (itself inside the volume), to dst in box order.
    const int64_t X = box.size().x, Y = box.size().y;
    const int64_t ox = originOf(4), oy = originOf(3), oz = originOf(2), oc = originOf(1),
                  ot = originOf(0);
    const int64_t xs = std::max(ox, box.lo.x), xe = std::min(ox + chunkOf(4), box.hi.x);
    const int64_t ys = std::max(oy, box.lo.y), ye = std::min(oy + chunkOf(3), box.hi.y);
    const int64_t zs = std::max(oz, box.lo.z), ze = std::min(oz + chunkOf(2), box.hi.z);
    if (xs >= xe || ys >= ye || zs >= ze) return;
    const int64_t C = int64_t(mChannels.size());
    const int64_t tOff = (mTime - ot) * strideOf(0);
    for (int64_t k = 0; k < C; ++k) {
        const int64_t c = mChannels[size_t(k)];
        if (c < oc || c >= oc + chunkOf(1)) continue;
        const int64_t cOff = tOff + (c - oc) * strideOf(1);
        for (int64_t z = zs; z < ze; ++z)
            for (int64_t y = ys; y < ye; ++y) {
                std::byte* out =
                    dst.data() +
                    ((((z - box.lo.z) * Y + y - box.lo.y) * X + xs - box.lo.x) * C + k) *
                        int64_t(bytes);
                const int64_t n = xe - xs;
                const std::byte* in = chunk + (cOff + (z - oz) * strideOf(2) +
                                               (y - oy) * strideOf(3) + (xs - ox) * strideOf(4)) *
                                                  int64_t(bytes);
                switch (bytes) {
                    case 1:
                        copyRun<1>(out, C, in, strideOf(4), n);
                        break;
                    case 2:
                        copyRun<2>(out, C, in, strideOf(4), n);
                        break;
                    case 4:
                        copyRun<4>(out, C, in, strideOf(4), n);
                        break;
                    default:
                        copyRun<8>(out, C, in, strideOf(4), n);
                }
            }
    }
}

void ZarrReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    const uint64_t voxelBytes = scalarBytes(mInfo.type) * mChannels.size();
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceSamples() * voxelBytes);
    if (count == 0) return;
    const Array& a = *mArray;
    auto chunkOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{1} : a.chunks[size_t(d)];
    };
    const int64_t cz = chunkOf(2), ct = chunkOf(0);
    const int64_t nx = mGridX, ny = mGridY;
    // The chunks of one z-row that have files, in the array's axis order: the rest is fill.
    std::vector<std::vector<int64_t>> rowChunks;
    const size_t n = a.shape.size();
    const uint64_t rowBytes = uint64_t(nx * ny) * mCChunks.size() * a.chunkBytes;  // < 2^22*16*2^31
    const size_t bytes = scalarBytes(a.type);
    const int64_t C = int64_t(mChannels.size());
    const Box3i slab{{0, 0, z0}, {mInfo.dims.x, mInfo.dims.y, z0 + count}};
    for (int64_t row = z0 / cz; row * cz < z0 + count; ++row) {
        const int64_t rowZ0 = row * cz, rowZ1 = std::min(rowZ0 + cz, mInfo.dims.z);
        const bool whole = z0 <= rowZ0 && z0 + count >= rowZ1;
        // The slices of this row start as fill; the chunk files present are copied over them.
        {
            const int64_t s0 = std::max(rowZ0, z0) - z0, s1 = std::min(rowZ1, z0 + count) - z0;
            std::byte* out =
                dst.data() + size_t(s0) * size_t(mInfo.sliceSamples()) * size_t(C) * bytes;
            fill(out, size_t(s1 - s0) * size_t(mInfo.sliceSamples()) * size_t(C));
        }
        // Uncompressed chunks are read again rather than kept: a copy costs less than the
        // memory of a row of chunks (and its page faults).
        const bool cache = !whole && a.codec != Codec::None && rowBytes <= kMaxRowCacheBytes;
        if (cache && mCachedRow != row) {
            // The buffers are kept for the next row: fresh ones would cost a page fault per 4 KiB
            // again (a chunk is decoded or read straight into them).
            for (auto& [key, buf] : mRowCache)
                if (buf.size()) mSpare.push_back(std::move(buf));
            mRowCache.clear();
            mCachedRow = -1;
        }
        rowChunks.clear();
        const auto first =
            std::lower_bound(mPresent.begin(), mPresent.end(), std::pair{row, uint64_t{0}});
        for (auto it = first; it != mPresent.end() && it->first == row; ++it) {
            const uint64_t xi = it->second % uint64_t(mGridX);
            const uint64_t yi = (it->second / uint64_t(mGridX)) % uint64_t(mGridY);
            const uint64_t slot = it->second / uint64_t(mGridX) / uint64_t(mGridY);
            std::vector<int64_t> idx(n, 0);
            const int64_t byRole[5] = {mTime / ct, mCChunks[size_t(slot)], row, int64_t(yi),
                                       int64_t(xi)};
            for (int role = 0; role < 5; ++role)
                if (mDimOf[size_t(role)] >= 0) idx[size_t(mDimOf[size_t(role)])] = byRole[role];
            rowChunks.push_back(std::move(idx));
        }
        for (const auto& idx : rowChunks) {
            if (cache) {
                auto it = mRowCache.find(idx);
                if (it == mRowCache.end()) {
                    LazyBuffer buf;
                    if (!mSpare.empty()) {
                        buf = std::move(mSpare.back());
                        mSpare.pop_back();
                    }
                    bool present = false;
                    decodeChunk(idx, buf, present);
                    it = mRowCache.emplace(idx, std::move(buf)).first;
                }
                if (it->second.size()) copyChunk(idx, it->second.data(), slab, dst);
            } else {
                bool present = false;
                decodeChunk(idx, mChunk, present);
                if (present) copyChunk(idx, mChunk.data(), slab, dst);
            }
        }
        if (cache) mCachedRow = row;
    }
}

void ZarrReader::fill(std::byte* out, size_t samples) const {
    const Array& a = *mArray;
    const size_t bytes = scalarBytes(a.type);
    if (std::all_of(a.fill.begin(), a.fill.end(), [](std::byte b) { return b == std::byte{0}; }))
        std::memset(out, 0, samples * bytes);
    else
        for (size_t i = 0; i < samples; ++i) std::memcpy(out + i * bytes, a.fill.data(), bytes);
}

void ZarrReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    VOXWALL_CHECK((!box.empty() && Box3i{{0, 0, 0}, mInfo.dims}.contains(box)));
    const size_t C = mChannels.size();
    VOXWALL_CHECK(dst.size() == uint64_t(box.volume()) * scalarBytes(mInfo.type) * C);
    const Array& a = *mArray;
    auto chunkOf = [&](int role) {
        const int d = mDimOf[size_t(role)];
        return d < 0 ? int64_t{1} : a.chunks[size_t(d)];
    };
    const int64_t cz = chunkOf(2), cy = chunkOf(3), cx = chunkOf(4), ct = chunkOf(0);
    fill(dst.data(), size_t(box.volume()) * C);
    // Every chunk file that meets the box, decoded once for it: a chunk across regions'
    // borders is decoded again for each (no row of chunks is kept: the memory is the bound's).
    const int64_t x0 = box.lo.x / cx, x1 = (box.hi.x - 1) / cx;
    const uint64_t gx = uint64_t(mGridX), gy = uint64_t(mGridY);
    std::vector<int64_t> idx(a.shape.size(), 0);
    for (int64_t row = box.lo.z / cz; row <= (box.hi.z - 1) / cz; ++row)
        for (uint64_t slot = 0; slot < mCChunks.size(); ++slot)
            for (int64_t y = box.lo.y / cy; y <= (box.hi.y - 1) / cy; ++y) {
                const uint64_t key0 = (slot * gy + uint64_t(y)) * gx;
                auto it = std::lower_bound(mPresent.begin(), mPresent.end(),
                                           std::pair{row, key0 + uint64_t(x0)});
                for (;
                     it != mPresent.end() && it->first == row && it->second <= key0 + uint64_t(x1);
                     ++it) {
                    const int64_t byRole[5] = {mTime / ct, mCChunks[size_t(slot)], row, y,
                                               int64_t(it->second - key0)};
                    for (int role = 0; role < 5; ++role)
                        if (mDimOf[size_t(role)] >= 0)
                            idx[size_t(mDimOf[size_t(role)])] = byRole[role];
                    bool present = false;
                    decodeChunk(idx, mChunk, present);
                    if (present) copyChunk(idx, mChunk.data(), box, dst);
                }
            }
}

}  // namespace voxwall::io
