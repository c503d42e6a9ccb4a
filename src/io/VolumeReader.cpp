#include "voxwall/io/VolumeReader.h"

#include "voxwall/core/Error.h"
#include "voxwall/io/RawReader.h"

namespace voxwall::io {

namespace fs = std::filesystem;

std::unique_ptr<VolumeReader> openVolume(const fs::path& input, const ReaderOptions& options) {
    std::error_code ec;
    if (!fs::exists(input, ec)) fail<IoError>(input, "no such file or folder");
    std::string format = options.format;
    if (format.empty()) {
        if (options.dims) format = "raw";
    }
    if (format == "raw") {
        if (!options.dims) fail<ValueError>(input, "raw input needs --dims X,Y,Z and --type");
        return std::make_unique<RawReader>(input, *options.dims,
                                           options.type.value_or(SampleType::UInt8),
                                           options.bigEndian, options.headerBytes);
    }
    if (format.empty())
        fail<FormatError>(input, "unknown input format (give --format, or --dims/--type for raw)");
    fail<ValueError>(input, "unsupported --format '{}'", format);
}

}  // namespace voxwall::io
