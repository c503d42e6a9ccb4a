// VolumeReader.cpp — openVolume: picks the format reader from --format, the name and the content.
#include "voxwall/io/VolumeReader.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>

#include "voxwall/core/Error.h"
#include "voxwall/io/NiftiReader.h"
#include "voxwall/io/NrrdReader.h"
#include "voxwall/io/RawReader.h"
#include "voxwall/io/WindowedReader.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

bool endsWith(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The first bytes of a file (fewer if it is shorter); empty if it cannot be read.
std::string head(const fs::path& path, size_t n) {
    std::ifstream f(path, std::ios::binary);
    std::string s(n, '\0');
    f.read(s.data(), std::streamsize(n));
    s.resize(size_t(std::max<std::streamsize>(f.gcount(), 0)));
    return s;
}

std::string detectFile(const fs::path& path) {
    const std::string name = lower(path.filename().string());
    const std::string magic = head(path, 8);
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz") || endsWith(name, ".hdr") ||
        endsWith(name, ".hdr.gz") || endsWith(name, ".img") || endsWith(name, ".img.gz"))
        return "nifti";
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr") || NrrdReader::looksLike(path)) return "nrrd";
    if (NiftiReader::looksLike(path)) return "nifti";
    return "";
}

}  // namespace

std::unique_ptr<VolumeReader> openVolume(const fs::path& input, const ReaderOptions& options) {
    std::error_code ec;
    if (!fs::exists(input, ec)) fail<IoError>(input, "no such file or folder");
    std::string format = lower(options.format);
    if (format == "nii" || format == "nifti1" || format == "nifti2") format = "nifti";
    if (format.empty()) {
        if (options.dims)
            format = "raw";
        else if (!fs::is_directory(input, ec))
            format = detectFile(input);
    }
    if (format == "raw") {
        if (!options.dims) fail<ValueError>(input, "raw input needs --dims X,Y,Z and --type");
        return std::make_unique<RawReader>(input, *options.dims,
                                           options.type.value_or(SampleType::UInt8),
                                           options.bigEndian, options.headerBytes);
    }
    if (format == "nrrd") return toVolumeReader(std::make_unique<NrrdReader>(input, options), options);
    if (format == "nifti") return toVolumeReader(std::make_unique<NiftiReader>(input, options), options);
    if (format.empty())
        fail<FormatError>(input, "unknown input format (give --format, or --dims/--type for raw)");
    fail<ValueError>(input, "unsupported --format '{}'", format);
}

}  // namespace voxwall::io
