// NrrdReader.cpp — NRRD header parsing per teem's NRRD format specification (NRRD0001-0005).
#include "voxwall/io/NrrdReader.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "ChannelCopy.h"
#include "FileHead.h"
#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
    const size_t a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos) return "";
    const size_t b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

std::vector<std::string> words(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> w;
    for (std::string t; in >> t;) w.push_back(t);
    return w;
}

std::optional<ScalarType> nrrdType(std::string t) {
    static const std::map<std::string, ScalarType> kTypes = {
        {"signed char", ScalarType::Int8},
        {"int8", ScalarType::Int8},
        {"int8_t", ScalarType::Int8},
        {"uchar", ScalarType::UInt8},
        {"unsigned char", ScalarType::UInt8},
        {"uint8", ScalarType::UInt8},
        {"uint8_t", ScalarType::UInt8},
        {"short", ScalarType::Int16},
        {"short int", ScalarType::Int16},
        {"signed short", ScalarType::Int16},
        {"signed short int", ScalarType::Int16},
        {"int16", ScalarType::Int16},
        {"int16_t", ScalarType::Int16},
        {"ushort", ScalarType::UInt16},
        {"unsigned short", ScalarType::UInt16},
        {"unsigned short int", ScalarType::UInt16},
        {"uint16", ScalarType::UInt16},
        {"uint16_t", ScalarType::UInt16},
        {"int", ScalarType::Int32},
        {"signed int", ScalarType::Int32},
        {"int32", ScalarType::Int32},
        {"int32_t", ScalarType::Int32},
        {"uint", ScalarType::UInt32},
        {"unsigned int", ScalarType::UInt32},
        {"uint32", ScalarType::UInt32},
        {"uint32_t", ScalarType::UInt32},
        {"float", ScalarType::Float32},
        {"double", ScalarType::Float64},
    };
    std::transform(t.begin(), t.end(), t.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    const auto it = kTypes.find(t);
    if (it == kTypes.end()) return std::nullopt;
    return it->second;
}

bool nonSpatialKind(const std::string& k) {
    static const char* kinds[] = {
        "rgb-color", "rgba-color",       "hsv-color", "xyz-color", "3-color",  "4-color",
        "vector",    "covariant-vector", "normal",    "list",      "point",    "stub",
        "scalar",    "complex",          "2-vector",  "3-vector",  "4-vector", "3-gradient",
        "3-normal",  "4-color",          "quaternion"};
    std::string l = k;
    std::transform(l.begin(), l.end(), l.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return std::find(std::begin(kinds), std::end(kinds), l) != std::end(kinds);
}

// "(a,b,c) none (d,e,f)": one entry per axis, nullopt for "none".
std::vector<std::optional<double>> directionLengths(const fs::path& path, const std::string& v) {
    std::vector<std::optional<double>> out;
    size_t i = 0;
    while (i < v.size()) {
        if (std::isspace(static_cast<unsigned char>(v[i]))) {
            ++i;
        } else if (v[i] == '(') {
            const size_t j = v.find(')', i);
            if (j == std::string::npos)
                fail<FormatError>(path, "malformed space directions '{}'", v);
            std::string inner = v.substr(i + 1, j - i - 1);
            std::replace(inner.begin(), inner.end(), ',', ' ');
            double sum = 0;
            for (const auto& w : words(inner)) {
                char* end = nullptr;
                const double c = std::strtod(w.c_str(), &end);
                if (end == w.c_str() || *end != '\0' || !std::isfinite(c))
                    fail<FormatError>(path, "space directions '{}': '{}' is not a number", v, w);
                sum += c * c;
            }
            out.push_back(std::sqrt(sum));
            i = j + 1;
        } else if (v.compare(i, 4, "none") == 0) {
            out.push_back(std::nullopt);
            i += 4;
        } else {
            fail<FormatError>(path, "malformed space directions '{}'", v);
        }
    }
    return out;
}

int64_t parseInt(const fs::path& path, const std::string& field, const std::string& s) {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0') fail<FormatError>(path, "bad {} value '{}'", field, s);
    // strtoll saturates at LLONG_MAX: without this, 99999999999999999999 reads as 2^63 - 1.
    if (errno == ERANGE) fail<FormatError>(path, "{} value '{}' is out of range", field, s);
    return v;
}

// The header's fields (keys in lower case) and where attached data would start.
struct NrrdHeader {
    std::map<std::string, std::string> fields;
    bool blankSeen = false;  // a blank line ended the header: attached data follows it
    uint64_t end = 0;        // the offset after the blank line

    bool has(const char* key) const { return fields.count(key) > 0; }
    std::string get(const char* key) const {
        const auto it = fields.find(key);
        return it == fields.end() ? std::string() : it->second;
    }
    // A required field; FormatError naming it when absent.
    const std::string& need(const fs::path& path, const char* key) const {
        const auto it = fields.find(key);
        if (it == fields.end())
            fail<FormatError>(path, "NRRD header lacks the required '{}' field", key);
        return it->second;
    }
};

NrrdHeader readNrrdHeader(const fs::path& path) {
    checkRegularFile(path);  // before the open: a FIFO would block it forever
    std::ifstream f(path, std::ios::binary);
    if (!f) fail<IoError>(path, "cannot open");
    std::string line;
    if (!std::getline(f, line) || line.rfind("NRRD000", 0) != 0)
        fail<FormatError>(path, "not a NRRD file (no NRRD000x magic)");
    NrrdHeader h;
    while (std::getline(f, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) {
            h.blankSeen = true;
            break;
        }
        if (line[0] == '#') continue;
        if (line.find(":=") != std::string::npos) continue;  // key/value pairs: not ours
        const size_t c = line.find(": ");
        if (c == std::string::npos)
            fail<FormatError>(path, "malformed NRRD header line '{}'", line);
        std::string key = line.substr(0, c);
        std::transform(key.begin(), key.end(), key.begin(),
                       [](unsigned char ch) { return char(std::tolower(ch)); });
        h.fields[key] = trim(line.substr(c + 2));
        // "LIST" means file names follow, one a line: not supported (one data file only).
        if ((key == "data file" || key == "datafile") && h.fields[key] == "LIST")
            fail<FormatError>(path, "multi-file NRRD data ('data file: LIST') is not supported");
    }
    h.end = h.blankSeen ? uint64_t(f.tellg()) : 0;
    return h;
}

// The axes: their sizes (each 1..kMaxDim), kinds, and lengths (from the space directions or
// the spacings; nullopt where none or not spatial).
struct NrrdAxes {
    std::vector<int64_t> sizes;
    std::vector<std::string> kinds;
    std::vector<std::optional<double>> lengths;
};

NrrdAxes readNrrdAxes(const fs::path& path, const NrrdHeader& h) {
    const int64_t ndim = parseInt(path, "dimension", h.need(path, "dimension"));
    if (ndim < 1 || ndim > 16) fail<FormatError>(path, "bad NRRD dimension {}", ndim);
    NrrdAxes a;
    for (const auto& w : words(h.need(path, "sizes")))
        a.sizes.push_back(parseInt(path, "sizes", w));
    if (int64_t(a.sizes.size()) != ndim)
        fail<FormatError>(path, "'sizes' has {} values for dimension {}", a.sizes.size(), ndim);
    for (auto s : a.sizes)
        if (s <= 0 || s > kMaxDim)
            fail<FormatError>(path, "bad NRRD size {} (each axis 1..{})", s, kMaxDim);
    if (h.has("kinds")) a.kinds = words(h.get("kinds"));
    a.lengths.resize(size_t(ndim));
    if (h.has("space directions")) {
        auto d = directionLengths(path, h.get("space directions"));
        if (int64_t(d.size()) != ndim)
            fail<FormatError>(path, "'space directions' has {} entries for dimension {}", d.size(),
                              ndim);
        a.lengths = d;
    } else if (h.has("spacings")) {
        const auto w = words(h.get("spacings"));
        if (int64_t(w.size()) != ndim)
            fail<FormatError>(path, "'spacings' has {} values for dimension {}", w.size(), ndim);
        // Kept as written (NaN is the format's "no spacing"): the spatial axes' are checked
        // once the channel axis is known.
        for (size_t i = 0; i < w.size(); ++i) {
            char* end = nullptr;
            a.lengths[i] = std::strtod(w[i].c_str(), &end);
            if (end == w[i].c_str() || *end != '\0')
                fail<FormatError>(path, "'spacings' value '{}' is not a number", w[i]);
        }
    }
    return a;
}

GzipStream::Mode nrrdEncoding(const fs::path& path, const NrrdHeader& h) {
    const std::string& encoding = h.need(path, "encoding");
    if (encoding == "raw") return GzipStream::Mode::Raw;
    if (encoding == "gzip" || encoding == "gz") return GzipStream::Mode::Gzip;
    fail<FormatError>(path, "unsupported NRRD encoding '{}' (raw and gzip are)", encoding);
}

// Whether samples of `bytes` bytes must be swapped to native order (the 'endian' field, needed
// for samples of more than one byte).
bool nrrdSwap(const fs::path& path, const NrrdHeader& h, size_t bytes) {
    if (bytes > 1 && !h.has("endian"))
        fail<FormatError>(path, "NRRD header lacks 'endian' for {}-byte samples", bytes);
    const std::string endian = h.has("endian") ? h.get("endian") : "little";
    if (endian != "little" && endian != "big") fail<FormatError>(path, "bad endian '{}'", endian);
    return (endian == "big") != (std::endian::native == std::endian::big);
}

// Where the samples are: the file itself after the header, or the detached 'data file'.
struct NrrdData {
    fs::path file;
    uint64_t start = 0;  // bytes into the file
    uint64_t skip = 0;   // then bytes into the (decompressed) stream
};

NrrdData nrrdDataFile(const fs::path& path, const NrrdHeader& h) {
    const std::string dataFile = h.has("data file") ? h.get("data file") : h.get("datafile");
    if (dataFile.empty()) {
        if (!h.blankSeen)
            fail<FormatError>(
                path,
                "NRRD header has neither attached data (after a blank line) nor a 'data file'");
        return {path, h.end, 0};
    }
    if (words(dataFile).size() > 1)
        fail<FormatError>(path, "multi-file NRRD data ('data file: {}') is not supported",
                          dataFile);
    NrrdData d;
    d.file = fs::path(dataFile).is_absolute() ? fs::path(dataFile) : path.parent_path() / dataFile;
    std::error_code ec;
    if (!fs::exists(d.file, ec))
        fail<IoError>(d.file, "NRRD data file named by {} does not exist", path.string());
    checkRegularFile(d.file);  // a FIFO would block the open below forever
    return d;
}

// The line skip and byte skip fields applied to d (byte skip after decompression for gzip; -1:
// the data ends the raw file), and a raw file checked to hold `totalBytes` from there.
void applySkips(const fs::path& path, const NrrdHeader& h, GzipStream::Mode mode,
                uint64_t totalBytes, NrrdData& d) {
    auto field = [&](const char* spaced, const char* joined) -> int64_t {
        int64_t v = h.has(spaced) ? parseInt(path, spaced, h.get(spaced)) : 0;
        if (h.has(joined)) v = parseInt(path, joined, h.get(joined));
        return v;
    };
    const int64_t lineSkip = field("line skip", "lineskip");
    const int64_t byteSkip = field("byte skip", "byteskip");
    if (lineSkip > 0) {
        std::ifstream f(d.file, std::ios::binary);
        f.seekg(std::streamoff(d.start));
        std::string line;
        for (int64_t i = 0; i < lineSkip; ++i)
            if (!std::getline(f, line))
                fail<FormatError>(d.file, "truncated: fewer than {} lines to skip", lineSkip);
        d.start = uint64_t(f.tellg());
    }
    std::error_code ec;
    const uint64_t fileSize = fs::file_size(d.file, ec);
    if (byteSkip == -1) {
        if (mode != GzipStream::Mode::Raw)
            fail<FormatError>(path, "'byte skip: -1' needs raw encoding");
        if (fileSize < totalBytes)
            fail<FormatError>(d.file, "truncated: {} data bytes expected, file has {}", totalBytes,
                              fileSize);
        d.start = fileSize - totalBytes;
    } else if (byteSkip < 0) {
        fail<FormatError>(path, "bad byte skip {}", byteSkip);
    } else {
        d.skip = uint64_t(byteSkip);
    }
    if (!addChecked(d.skip, totalBytes))
        fail<FormatError>(path, "byte skip {} is out of range", byteSkip);
    if (mode == GzipStream::Mode::Raw) {
        d.start += d.skip;
        d.skip = 0;
        if (!ec && (fileSize < d.start || fileSize - d.start < totalBytes))
            fail<FormatError>(
                d.file, "truncated: header says {} data bytes from offset {}, file has {} bytes",
                totalBytes, d.start, fileSize);
    }
}

}  // namespace

bool NrrdReader::looksLike(const fs::path& path) {
    const std::string head = fileHead(path, 8);
    return head.size() == 8 && head.compare(0, 7, "NRRD000") == 0;
}

// The header, the axes (channels, dims, spacing, the volume read), the encoding, then the data:
// where it is, bounded, and checked to be there before anything is allocated for it.
NrrdReader::NrrdReader(const fs::path& path, const ReaderOptions& options) : StreamedReader(path) {
    const NrrdHeader h = readNrrdHeader(path);
    const auto type = nrrdType(h.need(path, "type"));
    if (!type) fail<FormatError>(path, "unsupported NRRD type '{}'", h.need(path, "type"));
    const NrrdAxes ax = readNrrdAxes(path, h);
    const int64_t ndim = int64_t(ax.sizes.size());
    // A leading non-spatial axis holds channels.
    size_t axis = 0;
    if (ndim >= 3 && ((!ax.kinds.empty() && nonSpatialKind(ax.kinds[0])) ||
                      (h.has("space directions") && !ax.lengths[0]))) {
        mChannels = ax.sizes[0];
        axis = 1;
    }
    const int64_t spatial = ndim - int64_t(axis);
    if (spatial < 2 || spatial > 4)
        fail<FormatError>(path, "NRRD with {} axes is not a 2D/3D/4D image", ndim);
    mInfo.dims = {ax.sizes[axis], ax.sizes[axis + 1], spatial >= 3 ? ax.sizes[axis + 2] : 1};
    const int64_t volumes = spatial == 4 ? ax.sizes[axis + 3] : 1;
    // A spatial axis's size: a space direction's length (0 is a degenerate axis) or a spacing
    // (negative: its magnitude, said; NaN, the format's "unknown", and `none`: 1 mm, said).
    // Without either field the axes are 1 mm (docs/FORMATS.md, "Spacing").
    const bool directions = h.has("space directions");
    for (int i = 0; i < std::min<int>(3, int(spatial)); ++i) {
        const auto& l = ax.lengths[axis + size_t(i)];
        const char name = "xyz"[i];
        const char* field = directions ? "space directions" : "spacings";
        if (!directions && !h.has("spacings")) continue;
        if (!l || std::isnan(*l))
            mInfo.spacing[size_t(i)] =
                unknownSize(path, fmt::format("{} {}", field, l ? "nan" : "none"), name);
        else
            mInfo.spacing[size_t(i)] = statedSize(path, field, name, *l);
    }
    std::string k0 = ax.kinds.empty() || axis == 0 ? std::string() : ax.kinds[0];
    std::transform(k0.begin(), k0.end(), k0.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    const bool colour =
        k0 == "rgb-color" || k0 == "rgba-color" || k0 == "3-color" || k0 == "4-color";
    mKeep = applyChannels(path, options,
                          fileChannels(path, mChannels, colour, *type == ScalarType::UInt8), mInfo);
    int64_t volume = 0;
    if (volumes > 1 && !options.volume)
        fail<FormatError>(path, "4D data with {} volumes: choose one with `volume` N (0..{})",
                          volumes, volumes - 1);
    if (options.volume) {
        volume = *options.volume;
        if (volume < 0 || volume >= volumes)
            fail<ValueError>(path, "`volume` {} out of range: the file has {} volume(s)", volume,
                             volumes);
    }
    mInfo.type = *type;
    mInfo.format = "nrrd";
    const size_t bytes = scalarBytes(*type);
    mSwap = nrrdSwap(path, h, bytes);
    const GzipStream::Mode mode = nrrdEncoding(path, h);
    NrrdData data = nrrdDataFile(path, h);
    // Bounded before any product (each size is already at most kMaxDim): the voxels of one
    // volume, then of all volumes and channels, then their bytes, none wrapping.
    const int64_t voxels = checkDims(path, mInfo.dims, "sizes");
    const auto all = mulChecked(voxels, volumes);
    const auto allSamples = all ? mulChecked(*all, mChannels) : std::nullopt;
    if (!allSamples || *allSamples > kMaxVoxels)
        fail<FormatError>(path, "sizes '{}' hold more than {} samples", h.need(path, "sizes"),
                          kMaxVoxels);
    const uint64_t volumeBytes = uint64_t(voxels) * bytes * uint64_t(mChannels);
    const uint64_t totalBytes = uint64_t(checkedBytes(path, *allSamples, int64_t(bytes)));
    applySkips(path, h, mode, totalBytes, data);
    mData = std::make_unique<GzipStream>(data.file, data.start, mode);
    // A gzip stream's length shows only at its end, but its file size bounds it: a header
    // claiming more than the file can inflate to is caught before anything is allocated.
    if (mData->maxSize() < data.skip + totalBytes)  // (skip is 0 for raw data: in start now)
        fail<FormatError>(
            data.file, "truncated: header says {} data bytes, the file can inflate to at most {}",
            data.skip + totalBytes, mData->maxSize());
    mDataOffset = data.skip + uint64_t(volume) * volumeBytes;
}

}  // namespace voxwall::io
