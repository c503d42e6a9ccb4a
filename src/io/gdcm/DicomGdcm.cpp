// gdcm/DicomGdcm.cpp — the GDCM side of the DICOM reader, built as the shared module
// libvoxwall_gdcm.so (DicomGdcm.h says why): gdcm::Scanner for the series layout,
// gdcm::Reader for multi-frame headers, gdcm::ImageReader per slice. Runs only in the reader's
// forked children.
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmScanner.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <type_traits>

#include "../DicomGdcm.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/SourceReader.h"

namespace voxwall::io::dicom {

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
const gdcm::Tag kSopClass(0x0008, 0x0016);
const gdcm::Tag kPixelSpacing(0x0028, 0x0030);
const gdcm::Tag kImagerPixelSpacing(0x0018, 0x1164);
const gdcm::Tag kNominalScannedPixelSpacing(0x0018, 0x2010);
const gdcm::Tag kGridFrameOffsets(0x3004, 0x000c);
const gdcm::Tag kSpacingBetweenSlices(0x0018, 0x0088);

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
    int bitsStored = 16;
    uint8_t planar = 0;
    double slope = 1, intercept = 0;
    std::array<double, 2> spacing{1, 1};
};

Layout layoutOf(const fs::path& file, const gdcm::Image& img, uint32_t frames) {
    Layout l;
    const uint32_t got = img.GetNumberOfDimensions() > 2 ? img.GetDimension(2) : 1;
    if (got != frames)
        fail<FormatError>(file, "GDCM reads {} frame(s), the header says {}", got, frames);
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
    l.bitsStored = pf.GetBitsStored();
    l.planar = img.GetPlanarConfiguration() == 1 && l.channels > 1 ? 1 : 0;
    l.slope = img.GetSlope();
    l.intercept = img.GetIntercept();
    if (!(l.slope != 0) || !std::isfinite(l.slope)) l.slope = 1;
    if (!std::isfinite(l.intercept)) l.intercept = 0;
    // As GDCM derives it (1 without a spacing tag); one that is no size is judged by the reader.
    l.spacing = {img.GetSpacing(0), img.GetSpacing(1)};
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

const gdcm::Tag kScanTags[] = {kSeriesUid,
                               kPosition,
                               kOrientation,
                               kInstance,
                               kRows,
                               kColumns,
                               kSlope,
                               kIntercept,
                               kFrames,
                               kSamples,
                               kBitsAllocated,
                               kBitsStored,
                               kHighBit,
                               kPixelRepresentation,
                               kSopClass,
                               kPixelSpacing,
                               kImagerPixelSpacing,
                               kNominalScannedPixelSpacing,
                               kGridFrameOffsets,
                               kSpacingBetweenSlices};

// A frame's geometry and value mapping, before the frames are grouped and sorted.
struct Candidate {
    fs::path file;
    uint32_t frame = 0;
    std::optional<std::array<double, 3>> position;
    std::array<double, 6> orientation{1, 0, 0, 0, 1, 0};
    bool hasOrientation = false;
    double order = 0;  // without positions: Instance Number, or the frame's place in its file
    double slope = 1, intercept = 0;
    std::string group;  // frames of one volume share it (stack, time point, orientation)
    std::optional<std::array<double, 2>> spacing;  // x, y in mm
};

// Pixel Spacing (or Imager / Nominal Scanned Pixel Spacing, as Secondary Capture, CR and DX write
// it): "row spacing\column spacing", returned as x (column), y (row), as stated: one that is no
// size (0, negative) is judged by the reader (DicomSeriesReader), not replaced here.
std::optional<std::array<double, 2>> spacingOf(const std::vector<double>& v) {
    if (v.size() >= 2) return std::array<double, 2>{v[1], v[0]};
    return std::nullopt;
}

bool isSize(const std::optional<std::array<double, 2>>& s) {
    return s && (*s)[0] > 0 && (*s)[1] > 0 && std::isfinite((*s)[0]) && std::isfinite((*s)[1]);
}

std::string orientationKey(const std::array<double, 6>& o) {
    return fmt::format("{:.3f}\\{:.3f}\\{:.3f}\\{:.3f}\\{:.3f}\\{:.3f}", o[0] + 0.0, o[1] + 0.0,
                       o[2] + 0.0, o[3] + 0.0, o[4] + 0.0, o[5] + 0.0);
}

// The text of a (string-valued) element of `ds`, "" if absent or empty.
std::string textOf(const gdcm::DataSet& ds, const gdcm::Tag& t) {
    if (!ds.FindDataElement(t)) return "";
    const gdcm::DataElement& de = ds.GetDataElement(t);
    const gdcm::ByteValue* bv = de.GetByteValue();
    if (!bv || bv->GetLength() == 0) return "";
    return trimmed(std::string(bv->GetPointer(), bv->GetLength()).c_str());
}

// A UL/US element of `ds` (frame indices), whatever the byte order GDCM read it in.
std::optional<uint32_t> unsignedOf(const gdcm::DataSet& ds, const gdcm::Tag& t) {
    if (!ds.FindDataElement(t)) return std::nullopt;
    const gdcm::DataElement& de = ds.GetDataElement(t);
    const gdcm::ByteValue* bv = de.GetByteValue();
    if (!bv) return std::nullopt;
    if (bv->GetLength() == 4) {
        uint32_t v;
        std::memcpy(&v, bv->GetPointer(), 4);
        return v;
    }
    if (bv->GetLength() == 2) {
        uint16_t v;
        std::memcpy(&v, bv->GetPointer(), 2);
        return v;
    }
    return std::nullopt;
}

// Item 1 of sequence `t` in `ds`, if there is one.
const gdcm::DataSet* firstItem(const gdcm::DataSet& ds, const gdcm::Tag& t,
                               std::vector<gdcm::SmartPointer<gdcm::SequenceOfItems>>& keep) {
    if (!ds.FindDataElement(t)) return nullptr;
    gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(t).GetValueAsSQ();
    if (!sq || sq->GetNumberOfItems() < 1) return nullptr;
    keep.push_back(sq);
    return &sq->GetItem(1).GetNestedDataSet();
}

const gdcm::Tag kSharedGroups(0x5200, 0x9229), kPerFrameGroups(0x5200, 0x9230);
const gdcm::Tag kPlanePositionSeq(0x0020, 0x9113), kPlaneOrientationSeq(0x0020, 0x9116);
const gdcm::Tag kPixelMeasuresSeq(0x0028, 0x9110), kValueTransformSeq(0x0028, 0x9145);
const gdcm::Tag kFrameContentSeq(0x0020, 0x9111), kStackId(0x0020, 0x9056);
const gdcm::Tag kTemporalIndex(0x0020, 0x9128);
const gdcm::Tag kEnergyWindows(0x0054, 0x0011), kDetectors(0x0054, 0x0021),
    kRotations(0x0054, 0x0051), kRrIntervals(0x0054, 0x0061), kTimeSlots(0x0054, 0x0071);

// The frames of a multi-frame file: Enhanced MR/CT/PET (per-frame and shared functional groups:
// Plane Position, Plane Orientation, Pixel Measures, Pixel Value Transformation, Frame Content),
// RT Dose (Image Position + Grid Frame Offset Vector), NM (frames in order, Spacing Between
// Slices; several energy windows, detectors, rotations, R-R intervals or time slots are several
// volumes, in that order), anything else (US cine, multi-frame SC/XA) in frame order.
std::vector<Candidate> framesOf(const fs::path& f, uint32_t frames,
                                const std::function<const char*(const gdcm::Tag&)>& get) {
    gdcm::Reader reader;
    reader.SetFileName(f.c_str());
    std::set<gdcm::Tag> skip{gdcm::Tag(0x7fe0, 0x0010)};
    if (!reader.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010), skip))
        fail<FormatError>(f, "cannot read the DICOM header");
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    std::vector<gdcm::SmartPointer<gdcm::SequenceOfItems>> keep;
    const gdcm::DataSet* shared = firstItem(ds, kSharedGroups, keep);
    gdcm::SmartPointer<gdcm::SequenceOfItems> perFrame;
    if (ds.FindDataElement(kPerFrameGroups))
        perFrame = ds.GetDataElement(kPerFrameGroups).GetValueAsSQ();
    const auto topSpacing = spacingOf(numbers(get(kPixelSpacing)));
    const auto topPosition = numbers(get(kPosition));
    const auto topOrientation = numbers(get(kOrientation));
    const auto topSlope = numbers(get(kSlope)), topIntercept = numbers(get(kIntercept));
    std::vector<Candidate> out(frames);
    for (uint32_t i = 0; i < frames; ++i) {
        Candidate& c = out[i];
        c.file = f;
        c.frame = i;
        c.order = i;
        c.slope = topSlope.empty() || topSlope[0] == 0 ? 1.0 : topSlope[0];
        c.intercept = topIntercept.empty() ? 0.0 : topIntercept[0];
        c.spacing = topSpacing;
        if (topOrientation.size() == 6) {
            std::copy(topOrientation.begin(), topOrientation.end(), c.orientation.begin());
            c.hasOrientation = true;
        }
    }
    if (perFrame && perFrame->GetNumberOfItems() > 0) {  // Enhanced: functional groups
        if (perFrame->GetNumberOfItems() != frames)
            fail<FormatError>(f, "{} per-frame functional groups for {} frames",
                              perFrame->GetNumberOfItems(), frames);
        for (uint32_t i = 0; i < frames; ++i) {
            Candidate& c = out[i];
            const gdcm::DataSet& own = perFrame->GetItem(i + 1).GetNestedDataSet();
            // A macro in the frame's own item, else in the shared one.
            auto macro = [&](const gdcm::Tag& t) -> const gdcm::DataSet* {
                if (const gdcm::DataSet* d = firstItem(own, t, keep)) return d;
                return shared ? firstItem(*shared, t, keep) : nullptr;
            };
            if (const auto* d = macro(kPlanePositionSeq)) {
                const auto p = numbers(textOf(*d, kPosition).c_str());
                if (p.size() == 3) c.position = std::array<double, 3>{p[0], p[1], p[2]};
            }
            if (const auto* d = macro(kPlaneOrientationSeq)) {
                const auto o = numbers(textOf(*d, kOrientation).c_str());
                if (o.size() == 6) {
                    std::copy(o.begin(), o.end(), c.orientation.begin());
                    c.hasOrientation = true;
                }
            }
            if (const auto* d = macro(kPixelMeasuresSeq))
                if (const auto sp = spacingOf(numbers(textOf(*d, kPixelSpacing).c_str())))
                    c.spacing = sp;
            if (const auto* d = macro(kValueTransformSeq)) {
                const auto sl = numbers(textOf(*d, kSlope).c_str());
                const auto in = numbers(textOf(*d, kIntercept).c_str());
                if (!sl.empty() && sl[0] != 0 && std::isfinite(sl[0])) c.slope = sl[0];
                if (!in.empty() && std::isfinite(in[0])) c.intercept = in[0];
            }
            std::string stack, time;
            if (const auto* d = macro(kFrameContentSeq)) {
                stack = textOf(*d, kStackId);
                if (const auto t = unsignedOf(*d, kTemporalIndex)) time = std::to_string(*t);
            }
            c.group = (stack.empty() ? "" : "stack " + stack) +
                      (time.empty() ? "" : (stack.empty() ? "" : ", ") + ("time " + time));
        }
        return out;
    }
    const auto gfov = numbers(get(kGridFrameOffsets));
    if (!gfov.empty()) {  // RT Dose: offsets along the normal from Image Position
        if (gfov.size() != frames)
            fail<FormatError>(f, "Grid Frame Offset Vector has {} values for {} frames",
                              gfov.size(), frames);
        if (topPosition.size() != 3)
            fail<FormatError>(f, "RT Dose without Image Position (Patient)");
        const auto& o = out[0].orientation;
        const std::array<double, 3> n{o[1] * o[5] - o[2] * o[4], o[2] * o[3] - o[0] * o[5],
                                      o[0] * o[4] - o[1] * o[3]};
        for (uint32_t i = 0; i < frames; ++i)
            out[i].position = std::array<double, 3>{topPosition[0] + gfov[i] * n[0],
                                                    topPosition[1] + gfov[i] * n[1],
                                                    topPosition[2] + gfov[i] * n[2]};
        return out;
    }
    // NM: the frames of several volumes, one after another (the outermost index first).
    uint64_t volumes = 1;
    std::string what;
    for (const auto& [tag, name] :
         {std::pair{kEnergyWindows, "energy windows"}, std::pair{kDetectors, "detectors"},
          std::pair{kRotations, "rotations"}, std::pair{kRrIntervals, "R-R intervals"},
          std::pair{kTimeSlots, "time slots"}}) {
        const auto n = unsignedOf(ds, tag);
        if (n && *n > 1) {
            volumes *= *n;
            what += fmt::format("{}{} {}", what.empty() ? "" : " x ", *n, name);
        }
    }
    if (volumes > 1) {
        if (frames % volumes != 0)
            fail<FormatError>(f, "{} frames do not divide into {} ({})", frames, volumes, what);
        const uint32_t per = uint32_t(frames / volumes);
        for (uint32_t i = 0; i < frames; ++i)
            out[i].group = fmt::format("volume {} of {} ({})", i / per, volumes, what);
    }
    return out;
}

// The scanned header values of every file of a scan: the tags of kScanTags each file has.
class ScanValues {
  public:
    // One scanner for all files (one per file costs ~80 ms each); a crash inside it names no
    // file, and the reader then finds the file by scanning each alone (blameScan).
    ScanValues(const fs::path& input, const std::vector<fs::path>& files) {
        std::vector<std::string> names;
        for (const auto& f : files) names.push_back(f.string());
        gdcm::Scanner scanner;
        for (const auto& t : kScanTags) scanner.AddTag(t);
        if (!scanner.Scan(names)) fail<FormatError>(input, "cannot scan the DICOM files");
        for (const auto& f : files) {
            if (!scanner.IsKey(f.c_str())) fail<FormatError>(f, "not a readable DICOM file");
            auto& v = mValues[f];
            for (const auto& t : kScanTags)
                if (const char* s = scanner.GetValue(f.c_str(), t)) v[t] = s;
        }
    }
    // The value of tag t in file f; nullptr when the file has none.
    const char* get(const fs::path& f, const gdcm::Tag& t) const {
        const auto& v = mValues.at(f);
        const auto it = v.find(t);
        return it == v.end() ? nullptr : it->second.c_str();
    }

  private:
    std::map<fs::path, std::map<gdcm::Tag, std::string>> mValues;
};

// Refuses a file whose pixel description, frame count or size cannot be right, before GDCM
// (which asserts, and aborts, on some impossible descriptions) or an allocation sees it.
void checkPixelDescription(const fs::path& f, const ScanValues& values, const std::string& ts) {
    auto value = [&](const gdcm::Tag& t) -> std::optional<double> {
        const auto v = numbers(values.get(f, t));
        if (v.empty()) return std::nullopt;
        return v[0];
    };
    const auto spp = value(kSamples), ba = value(kBitsAllocated), bs = value(kBitsStored),
               hb = value(kHighBit), pr = value(kPixelRepresentation), rows = value(kRows),
               cols = value(kColumns), frames = value(kFrames);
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
    // Every frame takes at least 8 bytes of the file (an encapsulated fragment's item
    // header): a larger count is corrupt, refused before anything is sized by it.
    std::error_code sizeEc;
    const auto fileSize = fs::file_size(f, sizeEc);
    if (frames && !(*frames >= 1 && *frames <= 1e7 && (sizeEc || *frames <= fileSize / 8.0)))
        fail<FormatError>(f, "corrupt Number of Frames ({}) for a file of {} bytes", *frames,
                          sizeEc ? 0 : fileSize);
    // GDCM asserts (aborts) on an RT Dose whose Grid Frame Offset Vector has no Number of
    // Frames beside it.
    const char* gfov = values.get(f, kGridFrameOffsets);
    if (!frames && gfov && !numbers(gfov).empty())
        fail<FormatError>(f,
                          "Grid Frame Offset Vector (3004,000C) without Number of Frames "
                          "(0028,0008): an incomplete RT Dose");
    // Uncompressed pixel data must be in the file: checked before GDCM allocates for it.
    const bool plain =
        ts == "1.2.840.10008.1.2" || ts == "1.2.840.10008.1.2.1" || ts == "1.2.840.10008.1.2.2";
    if (plain && rows && cols && ba && *ba >= 8) {
        const double need =
            *rows * *cols * spp.value_or(1) * std::floor(*ba / 8) * frames.value_or(1);
        if (!sizeEc && double(fileSize) < need)
            fail<FormatError>(f,
                              "truncated: {} frame(s) of {}x{} pixels of {} bits need {} "
                              "bytes, the file has {}",
                              frames.value_or(1), *cols, *rows, *ba, need, fileSize);
    }
}

// The files of the series the request names, or of the folder's only series.
std::vector<fs::path> chooseSeries(const ScanRequest& r, const ScanValues& values) {
    std::map<std::string, std::vector<fs::path>> series;
    for (const auto& f : r.files) series[trimmed(values.get(f, kSeriesUid))].push_back(f);
    auto list = [&] {
        std::string text;
        for (const auto& [u, v] : series)
            text += fmt::format("{}{} ({} files)", text.empty() ? "" : ", ", u, v.size());
        return text;
    };
    if (!r.series.empty()) {
        if (!series.count(r.series))
            fail<ValueError>(r.input, "no series with UID {}; the folder has: {}", r.series,
                             list());
        return series[r.series];
    }
    if (series.size() > 1)
        fail<FormatError>(r.input,
                          "{} DICOM series in one folder; choose one with `series` UID: {}",
                          series.size(), list());
    return series.begin()->second;
}

// A single-frame file's geometry and rescale.
Candidate fileCandidate(const fs::path& f, const ScanValues& values) {
    auto get = [&](const gdcm::Tag& t) { return numbers(values.get(f, t)); };
    Candidate c;
    c.file = f;
    const auto pos = get(kPosition);
    if (pos.size() == 3) c.position = std::array<double, 3>{pos[0], pos[1], pos[2]};
    const auto o = get(kOrientation);
    if (o.size() == 6) {
        std::copy(o.begin(), o.end(), c.orientation.begin());
        c.hasOrientation = true;
    }
    const auto inst = get(kInstance);
    c.order = inst.empty() ? 0.0 : inst[0];
    const auto sl = get(kSlope);
    const auto in = get(kIntercept);
    c.slope = sl.empty() || sl[0] == 0 || !std::isfinite(sl[0]) ? 1.0 : sl[0];
    c.intercept = in.empty() || !std::isfinite(in[0]) ? 0.0 : in[0];
    // The first of them that is a size, else the first one stated.
    for (const gdcm::Tag& t : {kPixelSpacing, kImagerPixelSpacing, kNominalScannedPixelSpacing}) {
        const auto sp = spacingOf(get(t));
        if (!c.spacing || isSize(sp)) c.spacing = sp;
        if (isSize(sp)) break;
    }
    return c;
}

// Every frame of the series, with its geometry: one candidate per file, or the frames of the
// series' one multi-frame file (then `multiFrame` is set and out.framesPerFile is its frame
// count).
std::vector<Candidate> seriesFrames(const std::vector<fs::path>& chosen, const ScanRequest& r,
                                    const ScanValues& values,
                                    const std::function<void(uint32_t)>& progress, Scanned& out,
                                    bool& multiFrame) {
    std::vector<Candidate> all;
    for (const auto& f : chosen) {
        const auto frames = numbers(values.get(f, kFrames));
        const uint32_t n = frames.empty() ? 1 : uint32_t(frames[0]);
        if (n > 1 || (!frames.empty() && values.get(f, kGridFrameOffsets))) {
            if (chosen.size() > 1)
                fail<FormatError>(f,
                                  "multi-frame DICOM ({} frames) in a folder of {} files of the "
                                  "series: give the file itself",
                                  n, chosen.size());
            progress(uint32_t(std::find(r.files.begin(), r.files.end(), f) - r.files.begin()));
            out.framesPerFile = n;
            multiFrame = true;
            return framesOf(f, n, [&](const gdcm::Tag& t) { return values.get(f, t); });
        }
        all.push_back(fileCandidate(f, values));
    }
    return all;
}

// The frames grouped into volumes (stack, time point, orientation), in the order they first
// appear.
struct VolumeGroups {
    std::map<std::string, std::vector<Candidate>> groups;
    std::vector<std::string> order;
    bool multiFrame = false;

    // Frames of different orientations are different stacks (a localizer's three planes):
    // cosines within 0.001 of a stack's first are that stack (writers' last digits differ).
    VolumeGroups(std::vector<Candidate> all, bool multiFrame_) : multiFrame(multiFrame_) {
        std::vector<std::array<double, 6>> orientations;
        for (auto& c : all) {
            if (!c.hasOrientation) continue;
            std::optional<size_t> same;
            for (size_t g = 0; g < orientations.size() && !same; ++g) {
                double d = 0;
                for (size_t k = 0; k < 6; ++k)
                    d = std::max(d, std::abs(orientations[g][k] - c.orientation[k]));
                if (d < 1e-3) same = g;
            }
            if (!same) {
                same = orientations.size();
                orientations.push_back(c.orientation);
            }
            c.group += (c.group.empty() ? "" : ", ") +
                       ("orientation " + orientationKey(orientations[*same]));
        }
        for (auto& c : all) {
            if (!groups.count(c.group)) order.push_back(c.group);
            groups[c.group].push_back(std::move(c));
        }
    }
    // "0: <group> (N files, first <file>); 1: ..." for messages.
    std::string list() const {
        std::string text;
        for (size_t i = 0; i < order.size(); ++i) {
            const auto& g = groups.at(order[i]);
            text += fmt::format(
                "{}{}: {} ({} {}, first {})", i ? "; " : "", i, order[i], g.size(),
                multiFrame ? "frames" : "files",
                multiFrame ? fmt::format("frame {}", g[0].frame) : g[0].file.filename().string());
        }
        return text;
    }
};

// The group to read: the one r.volume names, the only one, or (single-frame files that differ
// only in orientation: a localizer, a scout beside the stack) the largest, with a warning in
// out.warning naming what is left out.
std::string chooseVolume(const ScanRequest& r, const VolumeGroups& v, const fs::path& where,
                         Scanned& out) {
    const auto& order = v.order;
    if (r.volume && order.size() > 1) {
        const int k = *r.volume;
        if (k < 0 || size_t(k) >= order.size())
            fail<ValueError>(where, "`volume` {} out of range: {} volumes: {}", k, order.size(),
                             v.list());
        return order[size_t(k)];
    }
    if (r.volume && *r.volume != 0)
        fail<ValueError>(where, "`volume` {} out of range: the DICOM data is one volume",
                         *r.volume);
    if (order.size() == 1) return order[0];
    std::string pick;
    size_t most = 0, second = 0;
    for (const auto& g : order) {
        const size_t n = v.groups.at(g).size();
        if (n > most) {
            second = most, most = n, pick = g;
        } else if (n > second) {
            second = n;
        }
    }
    // (Multi-frame groups are stacks, time points or volumes: never one picked silently.)
    if (v.multiFrame || most == second || most < 2)
        fail<FormatError>(where,
                          "{} volumes in one {} (stacks, time points or orientations); "
                          "choose one with `volume` N: {}",
                          order.size(), v.multiFrame ? "file" : "series", v.list());
    std::string dropped;
    size_t count = 0;
    for (const auto& g : order)
        if (g != pick)
            for (const auto& c : v.groups.at(g)) {
                if (count < 8)
                    dropped += (dropped.empty() ? "" : ", ") + c.file.filename().string();
                ++count;
            }
    out.warning = fmt::format(
        "{}: {} slice(s) of another orientation left out (a localizer?): {}{}; reading the "
        "{} slices of {} (`volume` N chooses: {})",
        r.input.string(), count, dropped, count > 8 ? ", ..." : "", most, pick, v.list());
    return pick;
}

// Sorts the stack along its slice normal (by position when every frame has one, else by
// Instance Number or frame order) and returns the slice spacing: the median gap between
// positions, else a multi-frame file's Spacing Between Slices (as stated), else 1 mm.
double orderStack(std::vector<Candidate>& stack, bool multiFrame, const ScanValues& values) {
    const auto& o = stack[0].orientation;
    const std::array<double, 3> normal{o[1] * o[5] - o[2] * o[4], o[2] * o[3] - o[0] * o[5],
                                       o[0] * o[4] - o[1] * o[3]};
    bool allPositions = true;
    for (const auto& c : stack) allPositions = allPositions && c.position.has_value();
    if (allPositions)
        for (auto& c : stack)
            c.order = (*c.position)[0] * normal[0] + (*c.position)[1] * normal[1] +
                      (*c.position)[2] * normal[2];
    std::stable_sort(stack.begin(), stack.end(),
                     [](const Candidate& a, const Candidate& b) { return a.order < b.order; });
    auto nameOf = [&](const Candidate& c) {
        return multiFrame ? fmt::format("frame {}", c.frame) : c.file.filename().string();
    };
    if (allPositions && stack.size() > 1) {
        std::vector<double> gaps;
        for (size_t i = 1; i < stack.size(); ++i) {
            const double g = stack[i].order - stack[i - 1].order;
            if (g < 1e-6)
                fail<FormatError>(stack[i].file,
                                  "{}same image position as {} (a duplicate slice, or several "
                                  "time points or echoes?)",
                                  multiFrame ? nameOf(stack[i]) + ": " : "", nameOf(stack[i - 1]));
            gaps.push_back(g);
        }
        std::nth_element(gaps.begin(), gaps.begin() + ptrdiff_t(gaps.size() / 2), gaps.end());
        return gaps[gaps.size() / 2];
    }
    if (multiFrame) {
        // As stated, even if it is no size: the reader says so (DicomSeriesReader).
        const auto sbs = numbers(values.get(stack[0].file, kSpacingBetweenSlices));
        if (!sbs.empty()) return sbs[0];
    }
    return 1.0;
}

// The volume of the ordered stack into out: the first slice gives the layout, every slice must
// agree (rows/columns from the scan); the frames, the type, the dims and the spacing.
void describeVolume(const std::vector<Candidate>& stack, double dz, const ScanValues& values,
                    Scanned& out) {
    gdcm::ImageReader reader;
    reader.SetFileName(stack[0].file.c_str());
    if (!reader.Read()) fail<FormatError>(stack[0].file, "cannot read DICOM image");
    const Layout l = layoutOf(stack[0].file, reader.GetImage(), out.framesPerFile);
    for (const auto& c : stack) {
        const auto rows = numbers(values.get(c.file, kRows));
        const auto cols = numbers(values.get(c.file, kColumns));
        if (rows.size() != 1 || cols.size() != 1 || int64_t(rows[0]) != l.height ||
            int64_t(cols[0]) != l.width)
            fail<FormatError>(c.file, "slice is {}x{}, but {} is {}x{}", cols.empty() ? 0 : cols[0],
                              rows.empty() ? 0 : rows[0], stack[0].file.filename().string(),
                              l.width, l.height);
        out.frames.push_back({c.file, c.frame, c.slope, c.intercept});
    }
    // Colour: the samples per pixel; the reader chooses the channels (ReaderOptions::channels).
    out.channels = l.channels;
    out.stored = l.type;
    out.info.dims = {l.width, l.height, int64_t(out.frames.size())};
    checkDims(stack[0].file, out.info.dims);
    // Pixel Spacing (or its Imager/Nominal Scanned stand-ins, per frame in Enhanced files) when
    // the tags have it, else what GDCM derives; x is the column spacing.
    const auto sp = stack[0].spacing.value_or(l.spacing);
    out.info.spacing = {sp[0], sp[1], dz};
    out.info.format = "dicom";
    for (const auto& s : out.frames)
        if (s.slope != out.frames[0].slope || s.intercept != out.frames[0].intercept)
            out.perSliceRescale = true;
    if (out.perSliceRescale) {
        out.info.type = ScalarType::Float32;
    } else {
        out.info.type = out.stored;
        out.info.slope = out.frames[0].slope;
        out.info.intercept = out.frames[0].intercept;
    }
}

// The header scan, run in the forked child: every GDCM call on the files happens here. Check
// every file, group the frames into series and volumes, choose one, order it and describe it.
Scanned scanSeries(const ScanRequest& r, const std::function<void(uint32_t)>& progress) {
    const ScanValues values(r.input, r.files);
    for (const auto& f : r.files) {
        const auto ts = r.transferSyntax.find(f);
        checkPixelDescription(f, values, ts == r.transferSyntax.end() ? "" : ts->second);
    }
    const std::vector<fs::path> chosen = chooseSeries(r, values);
    Scanned out;
    bool multiFrame = false;
    std::vector<Candidate> all = seriesFrames(chosen, r, values, progress, out, multiFrame);
    VolumeGroups volumes(std::move(all), multiFrame);
    const fs::path where = multiFrame ? chosen[0] : r.input;
    std::vector<Candidate>& stack = volumes.groups[chooseVolume(r, volumes, where, out)];
    const double dz = orderStack(stack, multiFrame, values);
    progress(uint32_t(std::find(r.files.begin(), r.files.end(), stack[0].file) - r.files.begin()));
    describeVolume(stack, dz, values, out);
    return out;
}

// Bits Stored < the sample's width: the unused high bits are not part of the value (GDCM passes
// them on from JPEG 2000 / JPEG-LS streams, and native data may carry overlay bits there).
// Unsigned samples are masked; signed ones are sign-extended from bit Bits Stored - 1, as
// pydicom and GDCM's own tools do. Idempotent: already extended values stay as they are.
template <class T>
void fixHighBits(std::byte* p, size_t count, int bitsStored) {
    constexpr int width = int(sizeof(T) * 8);
    if (bitsStored <= 0 || bitsStored >= width) return;
    using U = std::make_unsigned_t<T>;
    const U mask = U((U(1) << bitsStored) - 1);
    for (size_t i = 0; i < count; ++i) {
        U u;
        std::memcpy(&u, p + i * sizeof(T), sizeof(T));
        u = U(u & mask);
        if constexpr (std::is_signed_v<T>) {
            if (u & (U(1) << (bitsStored - 1))) u = U(u | U(~mask));
        }
        std::memcpy(p + i * sizeof(T), &u, sizeof(T));
    }
}

void fixHighBits(ScalarType t, std::byte* p, size_t count, int bitsStored) {
    withScalarType(t, [&](auto v) {
        using T = decltype(v);
        // (float samples have no stored bits to fix)
        if constexpr (std::is_integral_v<T>) fixHighBits<T>(p, count, bitsStored);
    });
}

void decode(const DecodeRequest& r, std::span<std::byte> dst,
            const std::function<void(uint32_t)>& progress) {
    const int64_t z0 = r.z0, count = r.count;
    const auto& mSlices = r.slices;
    const ScalarType mStored = r.stored;
    const int mChannels = r.channels;
    const auto& mSelected = r.selected;
    const uint32_t mFramesPerFile = r.framesPerFile;
    const bool mPerSliceRescale = r.perSliceRescale;
    std::vector<char> mBuffer;
    const size_t n = size_t(r.width) * size_t(r.height), bytes = scalarBytes(mStored);
    const size_t frameBytes = n * bytes * size_t(mChannels);
    fs::path loaded;      // the file whose frames mBuffer holds (a multi-frame file: all of them)
    bool planar = false;  // its Planar Configuration is 1 (files of a series may differ)
    for (int64_t i = 0; i < count; ++i) {
        progress(uint32_t(z0 + i));
        const FrameRef& s = mSlices[size_t(z0 + i)];
        if (loaded.empty() || loaded != s.file) {
            gdcm::ImageReader reader;
            reader.SetFileName(s.file.c_str());
            if (!reader.Read())
                fail<FormatError>(s.file, "cannot read DICOM image (corrupt or truncated?)");
            const gdcm::Image& img = reader.GetImage();
            const Layout l = layoutOf(s.file, img, mFramesPerFile);
            if (l.width != r.width || l.height != r.height || l.type != mStored ||
                l.channels != mChannels)
                fail<FormatError>(s.file,
                                  "slice is {}x{} {} ({} samples), the series is {}x{} {} "
                                  "({} samples)",
                                  l.width, l.height, io::scalarTypeName(l.type), l.channels,
                                  r.width, r.height, io::scalarTypeName(mStored), mChannels);
            const size_t need = frameBytes * mFramesPerFile;
            // GDCM pads incomplete uncompressed pixel data and carries on ("use at own risk").
            if (!reader.GetFile().GetHeader().GetDataSetTransferSyntax().IsEncapsulated())
                checkPixelDataComplete(s.file, need);
            const size_t len = img.GetBufferLength();
            if (len < need) fail<FormatError>(s.file, "pixel data too short ({} bytes)", len);
            mBuffer.resize(len);
            if (!img.GetBuffer(mBuffer.data()))
                fail<FormatError>(s.file, "cannot decode pixel data");
            fixHighBits(mStored, reinterpret_cast<std::byte*>(mBuffer.data()), need / bytes,
                        l.bitsStored);
            planar = l.planar != 0;
            loaded = s.file;
        }
        VOXWALL_CHECK(s.frame < mFramesPerFile);
        std::byte* out = dst.data() + size_t(i) * r.sliceBytes;
        const auto* in = reinterpret_cast<const std::byte*>(mBuffer.data()) + s.frame * frameBytes;
        const size_t c = mSelected.size();
        const size_t outBytes = mPerSliceRescale ? 4 : bytes;
        for (size_t k = 0; k < n; ++k)
            for (size_t j = 0; j < c; ++j) {
                // Planar Configuration 1: all of channel 0, then all of channel 1, ...
                const size_t ch = size_t(mSelected[j]);
                const size_t at = planar ? ch * n + k : k * size_t(mChannels) + ch;
                const std::byte* src = in + at * bytes;
                std::byte* to = out + (k * c + j) * outBytes;
                if (!mPerSliceRescale) {
                    std::memcpy(to, src, bytes);
                    continue;
                }
                const float v = float(s.slope * sampleAsDouble(mStored, src) + s.intercept);
                std::memcpy(to, &v, 4);
            }
    }
}

Scanned scanApi(const ScanRequest& r, const std::function<void(uint32_t)>& progress) {
    // GDCM reports oddities on stderr; our errors say what matters, once, naming the file.
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
    return scanSeries(r, progress);
}

void scanOne(const fs::path& f) {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
    gdcm::Scanner scanner;
    for (const auto& t : kScanTags) scanner.AddTag(t);
    scanner.Scan({f.string()});
}

void decodeApi(const DecodeRequest& r, std::span<std::byte> dst,
               const std::function<void(uint32_t)>& progress) {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
    decode(r, dst, progress);
}

const GdcmApi kApi{kGdcmApiVersion, scanApi, scanOne, decodeApi};

}  // namespace

}  // namespace voxwall::io::dicom

extern "C" __attribute__((visibility("default"))) const voxwall::io::dicom::GdcmApi*
voxwall_gdcm_api() {
    return &voxwall::io::dicom::kApi;
}
