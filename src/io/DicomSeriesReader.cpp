// DicomSeriesReader.cpp — gdcm::Scanner for the series layout, gdcm::ImageReader per slice.
#include "voxwall/io/DicomSeriesReader.h"

#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "ForkedCall.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/SliceStackReader.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

const gdcm::Tag kSeriesUid(0x0020, 0x000e);
const gdcm::Tag kPosition(0x0020, 0x0032);
const gdcm::Tag kOrientation(0x0020, 0x0037);
const gdcm::Tag kInstance(0x0020, 0x0013);
const gdcm::Tag kRows(0x0028, 0x0010);
const gdcm::Tag kColumns(0x0028, 0x0011);
const gdcm::Tag kSlope(0x0028, 0x1053);
const gdcm::Tag kIntercept(0x0028, 0x1052);
const gdcm::Tag kFrames(0x0028, 0x0008);
const gdcm::Tag kSamples(0x0028, 0x0002);
const gdcm::Tag kBitsAllocated(0x0028, 0x0100);
const gdcm::Tag kBitsStored(0x0028, 0x0101);
const gdcm::Tag kHighBit(0x0028, 0x0102);
const gdcm::Tag kPixelRepresentation(0x0028, 0x0103);

std::vector<double> numbers(const char* s) {
    std::vector<double> v;
    if (!s) return v;
    std::string t(s);
    std::replace(t.begin(), t.end(), '\\', ' ');
    std::istringstream in(t);
    for (double d; in >> d;) v.push_back(d);
    return v;
}

std::string trimmed(const char* s) {
    if (!s) return "";
    std::string t(s);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\0')) t.pop_back();
    return t;
}

struct Layout {
    int64_t width = 0, height = 0;
    ScalarType type = ScalarType::UInt16;
    int channels = 1;
    double slope = 1, intercept = 0;
    std::array<double, 2> spacing{1, 1};
};

Layout layoutOf(const fs::path& file, const gdcm::Image& img) {
    Layout l;
    if (img.GetNumberOfDimensions() > 2 && img.GetDimension(2) > 1)
        fail<FormatError>(
            file,
            "multi-frame DICOM ({} frames) is not supported; give a folder of single-frame slices",
            img.GetDimension(2));
    l.width = img.GetDimension(0);
    l.height = img.GetDimension(1);
    const gdcm::PixelFormat& pf = img.GetPixelFormat();
    l.channels = pf.GetSamplesPerPixel();
    switch (pf.GetScalarType()) {
        case gdcm::PixelFormat::UINT8:
            l.type = ScalarType::UInt8;
            break;
        case gdcm::PixelFormat::INT8:
            l.type = ScalarType::Int8;
            break;
        case gdcm::PixelFormat::UINT12:
        case gdcm::PixelFormat::UINT16:
            l.type = ScalarType::UInt16;
            break;
        case gdcm::PixelFormat::INT12:
        case gdcm::PixelFormat::INT16:
            l.type = ScalarType::Int16;
            break;
        case gdcm::PixelFormat::UINT32:
            l.type = ScalarType::UInt32;
            break;
        case gdcm::PixelFormat::INT32:
            l.type = ScalarType::Int32;
            break;
        case gdcm::PixelFormat::FLOAT32:
            l.type = ScalarType::Float32;
            break;
        case gdcm::PixelFormat::FLOAT64:
            l.type = ScalarType::Float64;
            break;
        default:
            fail<FormatError>(file, "unsupported DICOM pixel format {}",
                              pf.GetScalarTypeAsString());
    }
    l.slope = img.GetSlope();
    l.intercept = img.GetIntercept();
    if (!(l.slope != 0) || !std::isfinite(l.slope)) l.slope = 1;
    if (!std::isfinite(l.intercept)) l.intercept = 0;
    const double sx = img.GetSpacing(0), sy = img.GetSpacing(1);
    l.spacing = {sx > 0 ? sx : 1.0, sy > 0 ? sy : 1.0};
    return l;
}

// Finds the (7FE0,0010) element header near the end of the file (little-endian, explicit or
// implicit VR, declaring `expected` bytes, or one more for even padding) and checks that the file
// holds its whole value.
void checkPixelDataComplete(const fs::path& file, uint64_t expected) {
    std::ifstream f(file, std::ios::binary | std::ios::ate);
    const uint64_t size = uint64_t(f.tellg());
    auto le32 = [](const unsigned char* p) {
        return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    };
    auto isHeader = [&](const unsigned char* p, bool explicitVr, uint64_t& len) {
        if (p[0] != 0xe0 || p[1] != 0x7f || p[2] != 0x10 || p[3] != 0x00) return false;
        if (explicitVr && !(p[4] == 'O' && (p[5] == 'W' || p[5] == 'B'))) return false;
        len = explicitVr ? le32(p + 8) : le32(p + 4);
        return len == expected || len == expected + 1;
    };
    // The usual case, cheaply: the element is the last one, its header just before its value.
    for (const uint64_t pad : {uint64_t{0}, uint64_t{1}})
        for (const bool explicitVr : {true, false}) {
            const uint64_t hdr = explicitVr ? 12 : 8;
            if (size < expected + pad + hdr) continue;
            unsigned char h[12];
            f.seekg(std::streamoff(size - expected - pad - hdr));
            f.read(reinterpret_cast<char*>(h), std::streamsize(hdr));
            uint64_t len = 0;
            if (f && isHeader(h, explicitVr, len) && len == expected + pad) return;
            f.clear();
        }
    // Otherwise search the tail: a truncated file has the header closer to its end.
    const uint64_t window = std::min<uint64_t>(size, expected + 4096);
    std::vector<unsigned char> tail(window);
    f.seekg(std::streamoff(size - window));
    f.read(reinterpret_cast<char*>(tail.data()), std::streamsize(window));
    for (size_t i = 0; i + 12 <= window; ++i) {
        uint64_t len = 0;
        for (const bool explicitVr : {true, false}) {
            if (!isHeader(tail.data() + i, explicitVr, len)) continue;
            const uint64_t end = size - window + i + (explicitVr ? 12 : 8) + len;
            if (end > size)
                fail<FormatError>(file, "truncated pixel data: the file ends {} bytes short",
                                  end - size);
            return;
        }
    }
}

// Walks the File Meta Information (group 0002, always explicit VR little endian) before GDCM
// sees the file: Debian's GDCM asserts (aborts) on some malformed meta elements instead of
// reporting them.
// Returns the Transfer Syntax UID found there ("" if none).
std::string checkFileMeta(const fs::path& file) {
    std::ifstream f(file, std::ios::binary);
    std::vector<unsigned char> b(64 * 1024);
    f.read(reinterpret_cast<char*>(b.data()), std::streamsize(b.size()));
    b.resize(size_t(f.gcount()));
    if (b.size() < 132 || std::memcmp(b.data() + 128, "DICM", 4) != 0)
        return "";  // no meta: GDCM guesses
    static const char* kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD",
                                 "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                                 "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                                 "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    const bool whole = f.eof();  // the file is shorter than the buffer: b is all of it
    size_t i = 132;
    std::string ts;
    while (true) {
        if (i + 8 > b.size()) {
            if (whole)
                fail<FormatError>(file,
                                  "truncated DICOM file (it ends in the file meta information)");
            return ts;
        }
        const uint16_t group = uint16_t(b[i] | b[i + 1] << 8);
        if (group != 0x0002) return ts;  // end of the meta group
        const char vr[2] = {char(b[i + 4]), char(b[i + 5])};
        bool known = false;
        for (const char* k : kVrs) known = known || (k[0] == vr[0] && k[1] == vr[1]);
        if (!known) fail<FormatError>(file, "corrupt DICOM file meta information at byte {}", i);
        static const char* kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                      "SV", "UC", "UN", "UR", "UT", "UV"};
        bool longForm = false;
        for (const char* k : kLong) longForm = longForm || (k[0] == vr[0] && k[1] == vr[1]);
        uint64_t len;
        size_t hdr;
        if (longForm) {
            if (i + 12 > b.size()) fail<FormatError>(file, "truncated DICOM file meta information");
            len = uint32_t(b[i + 8]) | uint32_t(b[i + 9]) << 8 | uint32_t(b[i + 10]) << 16 |
                  uint32_t(b[i + 11]) << 24;
            hdr = 12;
        } else {
            len = uint32_t(b[i + 6]) | uint32_t(b[i + 7]) << 8;
            hdr = 8;
        }
        if (len == 0xffffffffu || i + hdr + len > b.size())
            fail<FormatError>(file, "corrupt DICOM file meta information at byte {}", i);
        const uint16_t element = uint16_t(b[i + 2] | b[i + 3] << 8);
        if (element == 0x0010)
            ts = trimmed(std::string(reinterpret_cast<const char*>(b.data() + i + hdr), size_t(len))
                             .c_str());
        i += hdr + size_t(len);
    }
}

}  // namespace

bool DicomSeriesReader::looksLike(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;  // a FIFO would block the open
    std::ifstream f(path, std::ios::binary);
    char buf[132]{};
    f.read(buf, 132);
    return f.gcount() == 132 && std::memcmp(buf + 128, "DICM", 4) == 0;
}

namespace {

// What the header scan finds, as it crosses from the forked child to the reader.
struct Scanned {
    std::vector<std::pair<fs::path, std::array<double, 2>>> slices;  // file, slope/intercept
    SourceInfo info;
    ScalarType stored = ScalarType::UInt16;
    int32_t channels = 1, channel = 0;
    bool perSliceRescale = false;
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

std::vector<std::byte> encode(const Scanned& s) {
    Out o;
    o.put(uint64_t(s.slices.size()));
    for (const auto& [f, si] : s.slices) {
        o.put(f.string());
        o.put(si[0]);
        o.put(si[1]);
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
    o.put(s.channel);
    o.put(uint8_t(s.perSliceRescale));
    return std::move(o.b);
}

Scanned decode(std::span<const std::byte> b) {
    In in{b};
    Scanned s;
    const auto n = in.get<uint64_t>();
    for (uint64_t i = 0; i < n; ++i) {
        fs::path f = in.str();
        const double slope = in.get<double>(), intercept = in.get<double>();
        s.slices.push_back({f, {slope, intercept}});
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
    s.channel = in.get<int32_t>();
    s.perSliceRescale = in.get<uint8_t>() != 0;
    return s;
}

const gdcm::Tag kScanTags[] = {
    kSeriesUid, kPosition,           kOrientation, kInstance, kRows,          kColumns,
    kSlope,     kIntercept,          kFrames,      kSamples,  kBitsAllocated, kBitsStored,
    kHighBit,   kPixelRepresentation};

// After a GDCM crash in the scan of all files: scans each alone, each in its own child, and
// returns the first that crashes GDCM (nullopt if none does alone).
std::optional<fs::path> blameScan(const std::vector<fs::path>& files) {
    for (const auto& f : files) {
        try {
            runForked({f}, f, "GDCM", [&](ForkedChannel& ch) {
                ch.progress(0);
                gdcm::Scanner scanner;
                for (const auto& t : kScanTags) scanner.AddTag(t);
                scanner.Scan({f.string()});
                return std::vector<std::byte>{};
            });
        } catch (const FormatError&) {
            return f;
        }
    }
    return std::nullopt;
}

// The header scan, run in the forked child: every GDCM call on the files happens here.
Scanned scanSeries(const fs::path& input, const std::vector<fs::path>& files,
                   const ReaderOptions& options, ForkedChannel& ch) {
    // One scanner for all files (one per file costs ~80 ms each); a crash inside it names no
    // file, and the reader then finds the file by scanning each alone (blameScan).
    std::map<fs::path, std::map<gdcm::Tag, std::string>> values;
    std::map<fs::path, std::string> transferSyntax;
    std::vector<std::string> names;
    for (const auto& f : files) {
        checkRegularFile(f);  // GDCM's open of a FIFO would block forever
        transferSyntax[f] = checkFileMeta(f);
        names.push_back(f.string());
    }
    gdcm::Scanner scanner;
    for (const auto& t : kScanTags) scanner.AddTag(t);
    if (!scanner.Scan(names)) fail<FormatError>(input, "cannot scan the DICOM files");
    for (const auto& f : files) {
        if (!scanner.IsKey(f.c_str())) fail<FormatError>(f, "not a readable DICOM file");
        auto& v = values[f];
        for (const auto& t : kScanTags)
            if (const char* s = scanner.GetValue(f.c_str(), t)) v[t] = s;
    }
    auto get = [&](const fs::path& f, const gdcm::Tag& t) -> const char* {
        const auto& v = values.at(f);
        const auto it = v.find(t);
        return it == v.end() ? nullptr : it->second.c_str();
    };
    auto indexOf = [&](const fs::path& f) {
        return uint32_t(std::find(files.begin(), files.end(), f) - files.begin());
    };
    Scanned out;
    // Group by series.
    std::map<std::string, std::vector<fs::path>> series;
    for (const auto& f : files) {
        // Debian's GDCM asserts (aborts) on some impossible pixel descriptions: refuse them first.
        auto value = [&](const gdcm::Tag& t) -> std::optional<double> {
            const auto v = numbers(get(f, t));
            if (v.empty()) return std::nullopt;
            return v[0];
        };
        const auto spp = value(kSamples), ba = value(kBitsAllocated), bs = value(kBitsStored),
                   hb = value(kHighBit), pr = value(kPixelRepresentation), rows = value(kRows),
                   cols = value(kColumns);
        const bool bad =
            (spp && *spp != 1 && *spp != 3 && *spp != 4) ||
            (ba && *ba != 1 && *ba != 8 && *ba != 12 && *ba != 16 && *ba != 32 && *ba != 64) ||
            (bs && (*bs < 1 || (ba && *bs > *ba))) || (hb && (*hb < 0 || (ba && *hb >= *ba))) ||
            (pr && *pr != 0 && *pr != 1) || (rows && *rows < 1) || (cols && *cols < 1);
        if (bad)
            fail<FormatError>(f,
                              "corrupt DICOM pixel description (samples {}, bits allocated {}, "
                              "stored {}, high bit {})",
                              spp.value_or(-1), ba.value_or(-1), bs.value_or(-1), hb.value_or(-1));
        // Uncompressed pixel data must be in the file: checked before GDCM allocates for it.
        const std::string& ts = transferSyntax[f];
        const bool plain =
            ts == "1.2.840.10008.1.2" || ts == "1.2.840.10008.1.2.1" || ts == "1.2.840.10008.1.2.2";
        if (plain && rows && cols && ba && *ba >= 8) {
            const double need = *rows * *cols * spp.value_or(1) * std::floor(*ba / 8);
            std::error_code ec;
            const auto size = fs::file_size(f, ec);
            if (!ec && double(size) < need)
                fail<FormatError>(f,
                                  "truncated: {}x{} pixels of {} bits need {} bytes, the file has "
                                  "{}",
                                  *cols, *rows, *ba, need, size);
        }
        series[trimmed(get(f, kSeriesUid))].push_back(f);
    }
    std::string uid;
    if (!options.series.empty()) {
        if (!series.count(options.series)) {
            std::string list;
            for (const auto& [u, v] : series)
                list += fmt::format("{}{} ({} files)", list.empty() ? "" : ", ", u, v.size());
            fail<ValueError>(input, "no series with UID {}; the folder has: {}", options.series,
                             list);
        }
        uid = options.series;
    } else if (series.size() > 1) {
        std::string list;
        for (const auto& [u, v] : series)
            list += fmt::format("{}{} ({} files)", list.empty() ? "" : ", ", u, v.size());
        fail<FormatError>(input, "{} DICOM series in one folder; choose one with --series UID: {}",
                          series.size(), list);
    } else {
        uid = series.begin()->first;
    }
    const auto& chosen = series[uid];
    // Order along the slice normal.
    const auto orient = numbers(get(chosen[0], kOrientation));
    std::array<double, 3> normal{0, 0, 1};
    if (orient.size() == 6) {
        normal = {orient[1] * orient[5] - orient[2] * orient[4],
                  orient[2] * orient[3] - orient[0] * orient[5],
                  orient[0] * orient[4] - orient[1] * orient[3]};
    }
    struct Keyed {
        fs::path file;
        double key;
        bool hasPosition;
    };
    std::vector<Keyed> keyed;
    bool allPositions = true;
    for (const auto& f : chosen) {
        const auto pos = numbers(get(f, kPosition));
        if (pos.size() == 3) {
            keyed.push_back(
                {f, pos[0] * normal[0] + pos[1] * normal[1] + pos[2] * normal[2], true});
        } else {
            allPositions = false;
            const auto inst = numbers(get(f, kInstance));
            keyed.push_back({f, inst.empty() ? 0.0 : inst[0], false});
        }
        const auto frames = numbers(get(f, kFrames));
        if (!frames.empty() && frames[0] > 1)
            fail<FormatError>(f,
                              "multi-frame DICOM ({} frames) is not supported; give a folder of "
                              "single-frame slices",
                              frames[0]);
    }
    std::stable_sort(keyed.begin(), keyed.end(),
                     [](const Keyed& a, const Keyed& b) { return a.key < b.key; });
    double dz = 1.0;
    if (allPositions && keyed.size() > 1) {
        std::vector<double> gaps;
        for (size_t i = 1; i < keyed.size(); ++i) {
            const double g = keyed[i].key - keyed[i - 1].key;
            if (g < 1e-6)
                fail<FormatError>(keyed[i].file, "same image position as {} (a duplicate slice?)",
                                  keyed[i - 1].file.filename().string());
            gaps.push_back(g);
        }
        std::nth_element(gaps.begin(), gaps.begin() + ptrdiff_t(gaps.size() / 2), gaps.end());
        dz = gaps[gaps.size() / 2];
    }
    // The first slice gives the layout; every slice must agree (rows/columns from the scan).
    ch.progress(indexOf(keyed[0].file));
    gdcm::ImageReader reader;
    reader.SetFileName(keyed[0].file.c_str());
    if (!reader.Read()) fail<FormatError>(keyed[0].file, "cannot read DICOM image");
    const Layout l = layoutOf(keyed[0].file, reader.GetImage());
    for (const auto& k : keyed) {
        const auto rows = numbers(get(k.file, kRows));
        const auto cols = numbers(get(k.file, kColumns));
        if (rows.size() != 1 || cols.size() != 1 || int64_t(rows[0]) != l.height ||
            int64_t(cols[0]) != l.width)
            fail<FormatError>(k.file, "slice is {}x{}, but {} is {}x{}", cols.empty() ? 0 : cols[0],
                              rows.empty() ? 0 : rows[0], keyed[0].file.filename().string(),
                              l.width, l.height);
        const auto sl = numbers(get(k.file, kSlope));
        const auto in = numbers(get(k.file, kIntercept));
        out.slices.push_back(
            {k.file, {sl.empty() || sl[0] == 0 ? 1.0 : sl[0], in.empty() ? 0.0 : in[0]}});
    }
    out.channels = l.channels;
    if (out.channels > 1) {
        out.channel = requireOneChannel(keyed[0].file, options, out.channels, "colour DICOM");
    }
    out.stored = l.type;
    out.info.dims = {l.width, l.height, int64_t(out.slices.size())};
    checkDims(keyed[0].file, out.info.dims);
    out.info.spacing = {l.spacing[0], l.spacing[1],
                        dz};  // GDCM gives x (column) then y (row) spacing
    out.info.format = "dicom";
    for (const auto& s : out.slices)
        if (s.second != out.slices[0].second) out.perSliceRescale = true;
    if (out.perSliceRescale) {
        out.info.type = ScalarType::Float32;
    } else {
        out.info.type = out.stored;
        out.info.slope = out.slices[0].second[0];
        out.info.intercept = out.slices[0].second[1];
    }
    return out;
}

}  // namespace

DicomSeriesReader::DicomSeriesReader(const fs::path& input, const ReaderOptions& options)
    : mInput(input) {
    // GDCM reports oddities on stderr; our errors say what matters, once, naming the file.
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
    std::error_code ec;
    std::vector<fs::path> files;
    if (fs::is_directory(input, ec)) {
        files = listSlices(
            input,
            [](const fs::path& p) {
                const std::string n = p.filename().string();
                return n != "DICOMDIR" &&
                       (looksLike(p) || p.extension() == ".dcm" || p.extension() == ".DCM");
            },
            "DICOM");
    } else {
        files = {input};
    }
    // GDCM runs in a forked child (ForkedCall.h says why): an abort there is an error here.
    const auto bytes = runForked(
        files, input, "GDCM",
        [&](ForkedChannel& ch) { return encode(scanSeries(input, files, options, ch)); }, {},
        [&] { return blameScan(files); });
    Scanned s = decode(bytes);
    for (auto& [f, si] : s.slices) {
        mSlices.push_back({f, si[0], si[1]});
        mFiles.push_back(f);
    }
    mInfo = s.info;
    mStored = s.stored;
    mChannels = s.channels;
    mChannel = s.channel;
    mPerSliceRescale = s.perSliceRescale;
}

void DicomSeriesReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    // Slices are decoded in a forked child (ForkedCall.h), a batch of up to 64 MB at a time into
    // mCache, so that the window's slice-by-slice passes cost one fork per batch, not per slice.
    const uint64_t sliceBytes = mInfo.sliceBytes();
    const int64_t batch = std::max<int64_t>(1, int64_t((uint64_t(64) << 20) / sliceBytes));
    for (int64_t z = z0; z < z0 + count; ++z) {
        if (z < mCacheZ0 || z >= mCacheZ0 + mCacheCount) {
            const int64_t n = std::min(std::max(batch, z0 + count - z), mInfo.dims.z - z);
            mCache.resize(size_t(uint64_t(n) * sliceBytes));
            mCacheCount = 0;
            runForked(
                mFiles, mInput, "GDCM",
                [&](ForkedChannel& ch) {
                    std::vector<std::byte> out(mCache.size());
                    decodeSlices(z, n, out, ch);
                    return out;
                },
                mCache.span());
            mCacheZ0 = z;
            mCacheCount = n;
        }
        std::memcpy(dst.data() + uint64_t(z - z0) * sliceBytes,
                    mCache.data() + uint64_t(z - mCacheZ0) * sliceBytes, sliceBytes);
    }
}

void DicomSeriesReader::decodeSlices(int64_t z0, int64_t count, std::span<std::byte> dst,
                                     ForkedChannel& ch) {
    const size_t n = mInfo.sliceSamples(), bytes = scalarBytes(mStored);
    for (int64_t i = 0; i < count; ++i) {
        ch.progress(uint32_t(z0 + i));
        const Slice& s = mSlices[size_t(z0 + i)];
        gdcm::ImageReader reader;
        reader.SetFileName(s.file.c_str());
        if (!reader.Read())
            fail<FormatError>(s.file, "cannot read DICOM image (corrupt or truncated?)");
        const gdcm::Image& img = reader.GetImage();
        const Layout l = layoutOf(s.file, img);
        if (l.width != mInfo.dims.x || l.height != mInfo.dims.y || l.type != mStored ||
            l.channels != mChannels)
            fail<FormatError>(s.file, "slice is {}x{} {}, the series is {}x{} {}", l.width,
                              l.height, scalarTypeName(l.type), mInfo.dims.x, mInfo.dims.y,
                              scalarTypeName(mStored));
        // GDCM pads incomplete uncompressed pixel data and carries on ("use at own risk").
        if (!reader.GetFile().GetHeader().GetDataSetTransferSyntax().IsEncapsulated())
            checkPixelDataComplete(s.file, n * bytes * size_t(mChannels));
        const size_t len = img.GetBufferLength();
        if (len < n * bytes * size_t(mChannels))
            fail<FormatError>(s.file, "pixel data too short ({} bytes)", len);
        mBuffer.resize(len);
        if (!img.GetBuffer(mBuffer.data())) fail<FormatError>(s.file, "cannot decode pixel data");
        std::byte* out = dst.data() + size_t(i) * mInfo.sliceBytes();
        const auto* in = reinterpret_cast<const std::byte*>(mBuffer.data());
        for (size_t k = 0; k < n; ++k) {
            const std::byte* src = in + (k * size_t(mChannels) + size_t(mChannel)) * bytes;
            if (!mPerSliceRescale) {
                std::memcpy(out + k * bytes, src, bytes);
                continue;
            }
            double raw = 0;
            switch (mStored) {
                case ScalarType::UInt8:
                    raw = double(uint8_t(*src));
                    break;
                case ScalarType::Int8:
                    raw = double(int8_t(*src));
                    break;
                case ScalarType::UInt16: {
                    uint16_t v;
                    std::memcpy(&v, src, 2);
                    raw = v;
                    break;
                }
                case ScalarType::Int16: {
                    int16_t v;
                    std::memcpy(&v, src, 2);
                    raw = v;
                    break;
                }
                case ScalarType::UInt32: {
                    uint32_t v;
                    std::memcpy(&v, src, 4);
                    raw = v;
                    break;
                }
                case ScalarType::Int32: {
                    int32_t v;
                    std::memcpy(&v, src, 4);
                    raw = v;
                    break;
                }
                case ScalarType::Float32: {
                    float v;
                    std::memcpy(&v, src, 4);
                    raw = v;
                    break;
                }
                case ScalarType::Float64: {
                    double v;
                    std::memcpy(&v, src, 8);
                    raw = v;
                    break;
                }
            }
            const float v = float(s.slope * raw + s.intercept);
            std::memcpy(out + k * 4, &v, 4);
        }
    }
}

}  // namespace voxwall::io
