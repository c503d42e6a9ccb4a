// VolumeReader.cpp — openVolume: picks the format reader from --format, the name and the content.
#include "voxwall/io/VolumeReader.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <map>

#include "Spacing.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/DicomSeriesReader.h"
#include "voxwall/io/NiftiReader.h"
#include "voxwall/io/NrrdReader.h"
#include "voxwall/io/PngSliceCodec.h"
#include "voxwall/io/RawReader.h"
#include "voxwall/io/RawSliceCodec.h"
#include "voxwall/io/Regions.h"
#include "voxwall/io/TiffReader.h"
#include "voxwall/io/WindowedReader.h"
#include "voxwall/io/ZarrReader.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

bool endsWith(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string ext(const fs::path& p) {
    return lower(p.extension().string());
}

bool isTiffName(const fs::path& p) {
    return ext(p) == ".tif" || ext(p) == ".tiff";
}
bool isPngName(const fs::path& p) {
    return ext(p) == ".png";
}

std::string canonicalFormat(const std::string& given) {
    static const std::map<std::string, std::string> kAliases = {
        {"nii", "nifti"}, {"nifti1", "nifti"}, {"nifti2", "nifti"},   {"nhdr", "nrrd"},
        {"tif", "tiff"},  {"dcm", "dicom"},    {"raw-slices", "raw"}, {"ome-zarr", "zarr"}};
    const std::string f = lower(given);
    const auto it = kAliases.find(f);
    return it == kAliases.end() ? f : it->second;
}

std::string detectFile(const fs::path& path) {
    const std::string name = lower(path.filename().string());
    // "DICM" at byte 128 first: a dual-format file's preamble may begin with TIFF magic.
    if (DicomSeriesReader::looksLike(path)) return "dicom";
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr") || NrrdReader::looksLike(path))
        return "nrrd";
    if (TiffReader::looksLike(path)) return "tiff";
    if (PngSliceCodec::looksLike(path)) return "png";
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz") || endsWith(name, ".hdr") ||
        endsWith(name, ".hdr.gz") || endsWith(name, ".img") || endsWith(name, ".img.gz") ||
        NiftiReader::looksLike(path))
        return "nifti";
    if (isTiffName(path)) return "tiff";
    if (isPngName(path)) return "png";
    return "";
}

// The format of a folder's slices: by the names, else by the first files' content.
std::string detectFolder(const fs::path& folder) {
    std::map<std::string, int> votes;
    std::error_code ec;
    int looked = 0;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        if (name.empty() || name[0] == '.' || !e.is_regular_file(ec)) continue;
        if (isTiffName(e.path()))
            ++votes["tiff"];
        else if (isPngName(e.path()))
            ++votes["png"];
        else if (ext(e.path()) == ".dcm" || ext(e.path()) == ".ima" ||
                 (looked < 8 && DicomSeriesReader::looksLike(e.path())))
            ++votes["dicom"];
        else if (looked < 8 && TiffReader::looksLike(e.path()))
            ++votes["tiff"];
        else if (looked < 8 && PngSliceCodec::looksLike(e.path()))
            ++votes["png"];
        ++looked;
    }
    if (looked == 0) fail<FormatError>(folder, "empty folder: no slice files");
    std::string best;
    int most = 0;
    for (const auto& [f, n] : votes)
        if (n > most) best = f, most = n;
    if (best.empty())
        fail<FormatError>(
            folder,
            "cannot tell the slice format (give `format`, or `dims` X,Y `type` for raw slices)");
    return best;
}

// Raw slices: the files with the folder's most common extension.
std::unique_ptr<SourceReader> rawFolder(const fs::path& folder, const ReaderOptions& o) {
    if (!o.dims || o.dims->x <= 0 || o.dims->y <= 0)
        fail<ValueError>(folder, "a folder of raw slices needs `dims` X,Y and `type`");
    std::map<std::string, int> exts;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec))
        if (e.is_regular_file(ec) && e.path().filename().string()[0] != '.') ++exts[ext(e.path())];
    std::string common;
    int most = 0;
    for (const auto& [x, n] : exts)
        if (n > most) common = x, most = n;
    auto files = listSlices(
        folder, [&](const fs::path& p) { return ext(p) == common; }, "raw");
    if (o.dims->z > 0 && o.dims->z != int64_t(files.size()))
        fail<FormatError>(folder, "`dims` says {} slices, the folder has {} files", o.dims->z,
                          files.size());
    const ScalarType type = o.type.value_or(SampleType::UInt8) == SampleType::UInt8
                                ? ScalarType::UInt8
                                : ScalarType::UInt16;
    return std::make_unique<SliceStackReader>(
        folder, std::move(files),
        std::make_unique<RawSliceCodec>(o.dims->x, o.dims->y, type, o.bigEndian, o.headerBytes));
}

}  // namespace

void VolumeReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    VOXWALL_CHECK(spansSlices(box, info().dims) && box.lo.z >= 0 && box.hi.z <= info().dims.z);
    readSlices(box.lo.z, box.size().z, dst);
}

void SourceReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    VOXWALL_CHECK(spansSlices(box, info().dims) && box.lo.z >= 0 && box.hi.z <= info().dims.z);
    readSlices(box.lo.z, box.size().z, dst);
}

std::vector<ChannelInfo> defaultChannels(int count, Interpretation i) {
    VOXWALL_CHECK(count >= 1 && count <= kMaxChannels);
    using C = std::array<uint8_t, 3>;
    if (i == Interpretation::Grey && count == 1) return {ChannelInfo{"grey"}};
    if ((i == Interpretation::Rgb && count == 3) || (i == Interpretation::Rgba && count == 4)) {
        std::vector<ChannelInfo> c{
            {"R", C{255, 0, 0}}, {"G", C{0, 255, 0}}, {"B", C{0, 0, 255}}, {"A", C{255, 255, 255}}};
        c.resize(size_t(count));
        return c;
    }
    static constexpr std::array<C, 6> palette{C{0, 255, 0},   C{255, 0, 255}, C{0, 255, 255},
                                              C{255, 255, 0}, C{255, 0, 0},   C{0, 0, 255}};
    std::vector<ChannelInfo> c;
    for (int k = 0; k < count; ++k)
        c.push_back({fmt::format("ch{}", k), palette[size_t(k) % palette.size()]});
    return c;
}

std::vector<int> selectChannels(const fs::path& file, const ReaderOptions& options, int available) {
    std::vector<int> out;
    if (options.channels.empty()) {
        for (int k = 0; k < available; ++k) out.push_back(k);
        return out;
    }
    for (int k : options.channels) {
        if (k < 0 || k >= available)
            fail<ValueError>(file,
                             "`channels` {} out of range: the input has {} channel(s) (0..{})", k,
                             available, available - 1);
        if (std::find(out.begin(), out.end(), k) != out.end())
            fail<ValueError>(file, "`channels` {} given twice", k);
        out.push_back(k);
    }
    return out;
}

int requireOneChannel(const fs::path& file, const ReaderOptions& options, int available,
                      std::string_view what) {
    if (options.channels.size() != 1)
        fail<FormatError>(file, "{} ({} channels): choose one with `channels` K (0..{})", what,
                          available, available - 1);
    return selectChannels(file, options, available)[0];
}

ChannelChoice chooseChannels(const fs::path& file, const ReaderOptions& options,
                             const std::vector<ChannelInfo>& all, Interpretation whole) {
    const int n = int(all.size());
    VOXWALL_CHECK(n >= 1);
    if (options.channels.empty() && n > kMaxChannels)
        fail<FormatError>(file,
                          "{} channels: at most {} are read, choose them with `channels` K[,K...]",
                          n, kMaxChannels);
    ChannelChoice c;
    c.index = selectChannels(file, options, n);
    for (int k : c.index) c.channels.push_back(all[size_t(k)]);
    bool identity = int(c.index.size()) == n;
    for (size_t j = 0; identity && j < c.index.size(); ++j) identity = c.index[j] == int(j);
    if (identity)
        c.interpretation = whole;
    else if (c.index.size() == 1)
        c.interpretation = Interpretation::Grey;
    else if (whole == Interpretation::Rgba && c.index == std::vector<int>{0, 1, 2})
        c.interpretation = Interpretation::Rgb;
    else
        c.interpretation = Interpretation::Multichannel;
    return c;
}

namespace {

std::unique_ptr<VolumeReader> openFormat(const fs::path& input, const ReaderOptions& options) {
    if (ZarrReader::isUrl(input.string()))
        fail<IoError>(input,
                      "only local folders are read (no http, s3 or gs client): download the "
                      "Zarr folder first");
    std::error_code ec;
    if (!fs::exists(input, ec)) fail<IoError>(input, "no such file or folder");
    const bool folder = fs::is_directory(input, ec);
    // Before anything opens it (detection reads its first bytes): a FIFO would block forever.
    if (!folder) checkRegularFile(input);
    std::string format = canonicalFormat(options.format);
    if (format.empty()) {
        if (options.dims)
            format = "raw";
        else
            format = ZarrReader::looksLike(input) ? "zarr"
                     : folder                     ? detectFolder(input)
                                                  : detectFile(input);
    }
    // Only multi-page TIFF (ImageJ hyperstacks, OME-TIFF) and Zarr (a `t` axis) have time points
    // to choose: anywhere else --time would be silently ignored.
    if (options.time && !(format == "tiff" && !folder) && format != "zarr")
        fail<ValueError>(
            input, "`time` applies to ImageJ hyperstacks, OME-TIFF and Zarr, not to {} input{}",
            format, format == "nifti" || format == "nrrd" ? " (4D: `volume` N)" : "");
    if (format == "raw") {
        if (folder) return toVolumeReader(rawFolder(input, options), options);
        if (!options.dims) fail<ValueError>(input, "raw input needs `dims` X,Y,Z and `type`");
        return std::make_unique<RawReader>(input, *options.dims,
                                           options.type.value_or(SampleType::UInt8),
                                           options.bigEndian, options.headerBytes);
    }
    if (format == "zarr")
        return toVolumeReader(std::make_unique<ZarrReader>(input, options), options);
    if (format == "nrrd")
        return toVolumeReader(std::make_unique<NrrdReader>(input, options), options);
    if (format == "nifti")
        return toVolumeReader(std::make_unique<NiftiReader>(input, options), options);
    if (format == "dicom")
        return toVolumeReader(std::make_unique<DicomSeriesReader>(input, options), options);
    if (format == "tiff") {
        if (!folder) return toVolumeReader(std::make_unique<TiffReader>(input, options), options);
        auto files = listSlices(input, isTiffName, "TIFF (.tif/.tiff)");
        return toVolumeReader(
            std::make_unique<SliceStackReader>(input, std::move(files),
                                               std::make_unique<TiffSliceCodec>(options)),
            options);
    }
    if (format == "png") {
        std::vector<fs::path> files =
            folder ? listSlices(input, isPngName, "PNG (.png)") : std::vector<fs::path>{input};
        return toVolumeReader(
            std::make_unique<SliceStackReader>(folder ? input : input, std::move(files),
                                               std::make_unique<PngSliceCodec>(options)),
            options);
    }
    if (format.empty())
        fail<FormatError>(input, "unknown input format (give `format`, or `dims`/`type` for raw)");
    fail<ValueError>(input, "unsupported `format` '{}' (raw, nifti, nrrd, tiff, png, dicom, zarr)",
                     format);
}

}  // namespace

std::unique_ptr<VolumeReader> openVolume(const fs::path& input, const ReaderOptions& options) {
    auto reader = openFormat(input, options);
    checkSpacing(input, reader->info().dims, reader->info().spacing);
    return reader;
}

}  // namespace voxwall::io
