// PyConvert.cpp — voxwall.convert: a numpy array, an iterable of z-slabs, or a file the
// command line reads, into a store, through the converter `voxwall convert` runs (the same
// bricks and manifest for the same samples and options; only the manifest's "source" differs).
//
// The samples reach the converter as an io::SourceReader, so uint8 and uint16 pass through and
// every other numeric type is windowed exactly as the command line windows a file's
// (WindowedReader.h). The convert runs without the GIL; after each brick layer it takes the GIL
// to report progress and to check for signals, so Ctrl-C stops it with KeyboardInterrupt and the
// converter removes the STORE.partial it was writing (Converter.h).
#include <fmt/format.h>

#include <cstring>

#include "PyCommon.h"
#include "voxwall/io/Regions.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/WindowedReader.h"
#include "voxwall/store/Converter.h"

namespace voxwall::python {
namespace {

namespace fs = std::filesystem;

/// numpy's name of a sample type ("uint8", "float32", ...) as voxwall's, or a ValueError.
io::ScalarType scalarType(const std::string& what, const std::string& name) {
    const auto t = io::parseScalarType(name);
    if (!t)
        throw ValueError(fmt::format(
            "{}: {} samples are not supported (uint8, uint16; int8, int16, int32, uint32, "
            "float32, float64 through a window)",
            what, name));
    return *t;
}

/// What the Python layer checked and passes down: the volume's description.
struct VolumeArgs {
    Vec3i dims;  ///< x, y, z
    int channels = 1;
    io::ScalarType type = io::ScalarType::UInt8;
    std::array<double, 3> spacing{1, 1, 1};
    std::optional<io::Interpretation> interpretation;
    std::vector<io::ChannelInfo> names;  ///< empty: the defaults for the interpretation
    std::string format = "numpy";
};

io::SourceInfo sourceInfo(const VolumeArgs& a, const std::string& what) {
    if (a.channels < 1 || a.channels > io::kMaxChannels)
        throw ValueError(fmt::format("{}: {} channels; a store holds 1..{}", what, a.channels,
                                     io::kMaxChannels));
    io::SourceInfo s;
    s.dims = a.dims;
    s.type = a.type;
    s.spacing = a.spacing;
    s.format = a.format;
    const bool u8 = a.type == io::ScalarType::UInt8;
    io::Interpretation interp = a.channels == 1         ? io::Interpretation::Grey
                                : a.channels == 3 && u8 ? io::Interpretation::Rgb
                                : a.channels == 4 && u8 ? io::Interpretation::Rgba
                                                        : io::Interpretation::Multichannel;
    if (a.interpretation) {
        interp = *a.interpretation;
        const int need = interp == io::Interpretation::Grey   ? 1
                         : interp == io::Interpretation::Rgb  ? 3
                         : interp == io::Interpretation::Rgba ? 4
                                                              : -1;
        if (need > 0 && need != a.channels)
            throw ValueError(fmt::format("interpretation {}: needs {} channel{}, {} has {}",
                                         io::toString(interp), need, need == 1 ? "" : "s", what,
                                         a.channels));
    }
    s.interpretation = interp;
    s.channels = io::defaultChannels(a.channels, interp);
    if (!a.names.empty()) {
        if (int(a.names.size()) != a.channels)
            throw ValueError(
                fmt::format("channel_names: {} given for {} channels", a.names.size(), a.channels));
        s.channels = a.names;
    }
    return s;
}

/// A C-contiguous array in memory: slices are copied straight from its buffer, without the GIL
/// (the caller keeps the array alive).
class ArraySource final : public io::SourceReader {
  public:
    ArraySource(io::SourceInfo info, const std::byte* data, fs::path name)
        : mInfo(std::move(info)), mData(data), mName(std::move(name)) {}
    const io::SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override {
        VOXWALL_CHECK(z0 >= 0 && z0 + count <= mInfo.dims.z);
        VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
        std::memcpy(dst.data(), mData + uint64_t(z0) * mInfo.sliceBytes(), dst.size());
    }
    bool readsRegions() const override { return true; }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override {
        const uint64_t vb = mInfo.sliceBytes() / mInfo.sliceSamples();
        io::forEachRegionRun(mInfo.dims, box, true, [&](uint64_t at, uint64_t n, uint64_t out) {
            std::memcpy(dst.data() + out * vb, mData + at * vb, n * vb);
        });
    }
    const fs::path& source() const override { return mName; }

  private:
    io::SourceInfo mInfo;
    const std::byte* mData;
    fs::path mName;
};

/// Slabs from Python: read(z0, n) returns slices z0..z0+n-1 as a C-contiguous array
/// (n, y, x[, c]) of the source's dtype; an array-like also gives regions,
/// readRegion(z0, z1, y0, y1, x0, x1) its [z0:z1, y0:y1, x0:x1]. Called from the converter's
/// reader thread, with the GIL taken for the call. A one-pass source (a generator) refuses to be
/// read from the start again (what the default window would need).
class SlabSource final : public io::SourceReader {
  public:
    SlabSource(io::SourceInfo info, py::object read, py::object readRegion, bool restartable,
               fs::path name)
        : mInfo(std::move(info)),
          mRead(std::move(read)),
          mReadRegion(std::move(readRegion)),
          mRestartable(restartable),
          mName(std::move(name)) {}
    ~SlabSource() override {
        py::gil_scoped_acquire gil;
        mRead = py::object();
        mReadRegion = py::object();
    }
    const io::SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override {
        if (z0 < mNext && !mRestartable)
            throw ValueError(fmt::format(
                "{}: an iterable of slabs is read once; give window=(lo, hi) for {} samples "
                "(the default window needs two passes)",
                mName.string(), io::scalarTypeName(mInfo.type)));
        py::gil_scoped_acquire gil;
        copyOut(mRead(z0, count), {{0, 0, z0}, {mInfo.dims.x, mInfo.dims.y, z0 + count}}, dst);
        mNext = z0 + count;
    }
    bool readsRegions() const override { return !mReadRegion.is_none(); }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override {
        if (!readsRegions()) return io::SourceReader::readRegion(box, dst);
        py::gil_scoped_acquire gil;
        copyOut(mReadRegion(box.lo.z, box.hi.z, box.lo.y, box.hi.y, box.lo.x, box.hi.x), box, dst);
    }
    const fs::path& source() const override { return mName; }

  private:
    // What Python returned for `box`, checked against its shape, into dst.
    void copyOut(const py::array& a, const Box3i& box, std::span<std::byte> dst) const {
        const Vec3i n = box.size();
        const auto expect = fmt::format(
            "({}, {}, {}{})", n.z, n.y, n.x,
            mInfo.channelCount() > 1 ? fmt::format(", {}", mInfo.channelCount()) : std::string());
        std::string got = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i)
            got += fmt::format("{}{}", i ? ", " : "", a.shape(i));
        got += a.ndim() == 1 ? ",)" : ")";
        if (got != expect || !(a.flags() & py::array::c_style) || size_t(a.nbytes()) != dst.size())
            throw ValueError(fmt::format("{}: voxels {} came as an array of shape {}, not {}",
                                         mName.string(), toString(box), got, expect));
        std::memcpy(dst.data(), a.data(), dst.size());
    }

    io::SourceInfo mInfo;
    py::object mRead, mReadRegion;
    bool mRestartable;
    int64_t mNext = 0;
    fs::path mName;
};

template <class T>
T get(const py::dict& d, const char* key, T fallback) {
    if (!d.contains(key) || d[key].is_none()) return fallback;
    return d[key].cast<T>();
}

std::optional<std::array<double, 2>> windowArg(const py::dict& d) {
    if (!d.contains("window") || d["window"].is_none()) return std::nullopt;
    const auto w = d["window"].cast<std::vector<double>>();
    if (w.size() != 2 || !(w[0] < w[1])) throw ValueError("window: must be (lo, hi) with lo < hi");
    return std::array<double, 2>{w[0], w[1]};
}

/// The converter's options from the keyword arguments (checked in the Python layer).
store::ConvertOptions convertOptions(const py::dict& d) {
    store::ConvertOptions o;
    if (d.contains("depth") && !d["depth"].is_none()) o.depth = d["depth"].cast<int>();
    o.levels = get<int>(d, "levels", 3);
    o.background = get<uint32_t>(d, "background", 0);
    o.threshold = get<uint32_t>(d, "threshold", 0);
    o.threads = get<unsigned>(d, "threads", 0);
    o.zstdLevel = get<int>(d, "zstd_level", 1);
    o.memoryBytes = get<uint64_t>(d, "memory_mb", store::kDefaultConvertMemoryMb) << 20;
    const auto layout = get<std::string>(d, "layout", "");
    if (!layout.empty())
        o.layout = layout == "files" ? store::BrickLayout::Files : store::BrickLayout::Shards;
    const auto ct = get<std::string>(d, "colour_transform", "none");
    o.colourTransform = ct == "rct"    ? store::ColourTransformChoice::Rct
                        : ct == "auto" ? store::ColourTransformChoice::Auto
                                       : store::ColourTransformChoice::None;
    o.force = get<bool>(d, "force", false);
    o.quiet = !get<bool>(d, "text_progress", false);
    return o;
}

VolumeArgs volumeArgs(const py::dict& d, const std::string& what) {
    VolumeArgs a;
    const auto shape = d["shape"].cast<std::vector<int64_t>>();  // z, y, x[, c]
    a.dims = {shape[2], shape[1], shape[0]};
    a.channels = shape.size() == 4 ? int(shape[3]) : 1;
    a.type = scalarType(what, d["dtype"].cast<std::string>());
    if (d.contains("spacing") && !d["spacing"].is_none()) {
        const auto s = d["spacing"].cast<std::vector<double>>();
        a.spacing = {s[0], s[1], s[2]};
    }
    if (d.contains("interpretation") && !d["interpretation"].is_none()) {
        const auto name = d["interpretation"].cast<std::string>();
        a.interpretation = io::parseInterpretation(name);
        if (!a.interpretation)
            throw ValueError(
                fmt::format("interpretation: '{}' is not grey, rgb, rgba or multichannel", name));
    }
    if (d.contains("channel_names") && !d["channel_names"].is_none())
        for (const auto& [name, colour] :
             d["channel_names"].cast<std::vector<std::pair<std::string, std::string>>>()) {
            io::ChannelInfo c;
            c.name = name;
            const auto rgb = store::parseColour(colour);
            if (!rgb)
                throw ValueError(
                    fmt::format("channel_names: colour '{}' of {} is not #rrggbb", colour, name));
            c.colour = *rgb;
            a.names.push_back(std::move(c));
        }
    return a;
}

/// Runs the converter without the GIL; progress and signals are looked at between layers.
void runConvert(io::VolumeReader& reader, const std::string& storePath, store::ConvertOptions o,
                const py::object& progress) {
    o.onLayer = [&progress](uint64_t done, uint64_t total) {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!progress.is_none()) progress(done, total);
    };
    py::gil_scoped_release release;
    store::convertVolume(reader, storePath, o);
}

std::unique_ptr<io::VolumeReader> windowed(std::unique_ptr<io::SourceReader> src,
                                           const py::dict& d) {
    io::ReaderOptions ro;
    ro.window = windowArg(d);
    if (d.contains("out_dtype") && !d["out_dtype"].is_none()) {
        const auto t = d["out_dtype"].cast<std::string>();
        ro.type = parseSampleType(t);
        if (!ro.type) throw ValueError(fmt::format("dtype: '{}' is not uint8 or uint16", t));
    }
    py::gil_scoped_release release;  // the default window reads the source twice
    return io::toVolumeReader(std::move(src), ro);
}

nlohmann::json sourceJson(const std::string& input, const std::string& format) {
    return store::sourceRecord(input, format, "voxwall " VOXWALL_VERSION " (python)");
}

void convertArray(const py::array& array, const std::string& storePath, const py::dict& d,
                  const py::object& progress) {
    const std::string what = d["what"].cast<std::string>();
    if (!(array.flags() & py::array::c_style))
        throw ValueError(fmt::format("{}: not C-contiguous", what));
    auto src = std::make_unique<ArraySource>(sourceInfo(volumeArgs(d, what), what),
                                             static_cast<const std::byte*>(array.data()), what);
    auto reader = windowed(std::move(src), d);
    auto o = convertOptions(d);
    o.source = sourceJson(what, "numpy");
    runConvert(*reader, storePath, std::move(o), progress);
}

void convertSlabs(const py::object& read, const py::object& readRegion, bool restartable,
                  const std::string& storePath, const py::dict& d, const py::object& progress) {
    const std::string what = d["what"].cast<std::string>();
    auto src = std::make_unique<SlabSource>(sourceInfo(volumeArgs(d, what), what), read, readRegion,
                                            restartable, what);
    auto reader = windowed(std::move(src), d);
    auto o = convertOptions(d);
    o.source = sourceJson(what, "slabs");
    runConvert(*reader, storePath, std::move(o), progress);
}

/// A file or folder as `voxwall convert INPUT` reads it (the same reader options).
void convertPath(const std::string& input, const std::string& storePath, const py::dict& d,
                 const py::object& progress) {
    io::ReaderOptions ro;
    ro.format = get<std::string>(d, "format", "");
    if (d.contains("dims") && !d["dims"].is_none()) {
        const auto v = d["dims"].cast<std::vector<int64_t>>();
        ro.dims = Vec3i{v[0], v[1], v.size() > 2 ? v[2] : 0};
    }
    if (d.contains("type") && !d["type"].is_none()) {
        const auto t = d["type"].cast<std::string>();
        ro.type = parseSampleType(t);
        if (!ro.type) throw ValueError(fmt::format("type: '{}' is not uint8 or uint16", t));
    }
    ro.bigEndian = get<bool>(d, "big_endian", false);
    ro.headerBytes = get<uint64_t>(d, "header_bytes", 0);
    ro.window = windowArg(d);
    if (d.contains("volume") && !d["volume"].is_none()) ro.volume = d["volume"].cast<int>();
    if (d.contains("channel") && !d["channel"].is_none())
        ro.channels = d["channel"].cast<std::vector<int>>();
    if (d.contains("time") && !d["time"].is_none()) ro.time = d["time"].cast<int>();
    ro.series = get<std::string>(d, "series", "");
    if (d.contains("scale_level") && !d["scale_level"].is_none())
        ro.scaleLevel = d["scale_level"].cast<int>();
    std::unique_ptr<io::VolumeReader> reader;
    {
        py::gil_scoped_release release;
        reader = io::openVolume(input, ro);
    }
    auto o = convertOptions(d);
    o.source = sourceJson(fs::absolute(input).string(), reader->info().format);
    runConvert(*reader, storePath, std::move(o), progress);
}

}  // namespace

void bindConvert(py::module_& m) {
    m.def("_convert_array", &convertArray, py::arg("array"), py::arg("store"), py::arg("options"),
          py::arg("progress"));
    m.def("_convert_slabs", &convertSlabs, py::arg("read"), py::arg("read_region"),
          py::arg("restartable"), py::arg("store"), py::arg("options"), py::arg("progress"));
    m.def("_convert_path", &convertPath, py::arg("input"), py::arg("store"), py::arg("options"),
          py::arg("progress"));
}

}  // namespace voxwall::python
