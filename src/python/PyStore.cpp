// PyStore.cpp — voxwall.open / voxwall.Store: a store's description and its samples as numpy
// arrays (the samples `voxwall extract` writes, C order z, y, x[, c]), and the errors.
#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "PyCommon.h"
#include "voxwall/core/OptionNames.h"
#include "voxwall/store/ProgressiveBox.h"
#include "voxwall/store/StoreSummary.h"

namespace voxwall::python {

void bindErrors(py::module_& m) {
    // FormatError (corrupt or unsupported content) is a ValueError; a missing or unwritable
    // file an OSError; the environment (no GL, a bug) a RuntimeError. The message is the
    // command line's one line.
    // The fields libraries name in messages (core/OptionNames.h) are named as the keyword
    // arguments that set them.
    setOptionNames({{"format", "format"},
                    {"dims", "dims"},
                    {"type", "type"},
                    {"bigEndian", "big_endian"},
                    {"headerBytes", "header_bytes"},
                    {"window", "window"},
                    {"volume", "volume"},
                    {"channels", "channel"},
                    {"time", "time"},
                    {"series", "series"},
                    {"scaleLevel", "scale_level"},
                    {"levels", "levels"},
                    {"depth", "depth"},
                    {"zstdLevel", "zstd_level"},
                    {"background", "background"},
                    {"threads", "threads"},
                    {"threshold", "threshold"},
                    {"replace", "force"},
                    {"wall", "wall"}});
    static py::exception<FormatError> formatError(m, "FormatError", PyExc_ValueError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const FormatError& e) {
            PyErr_SetString(formatError.ptr(), withOptionNames(e.what()).c_str());
        } catch (const ValueError& e) {
            PyErr_SetString(PyExc_ValueError, withOptionNames(e.what()).c_str());
        } catch (const IoError& e) {
            PyErr_SetString(PyExc_OSError, withOptionNames(e.what()).c_str());
        } catch (const Error& e) {
            PyErr_SetString(PyExc_RuntimeError, withOptionNames(e.what()).c_str());
        }
    });
}

Store::Store(const std::string& path)
    : mPath(path), mStore(std::make_shared<store::VolumeStore>(path)) {}

const store::VolumeStore& Store::get() const {
    if (!mStore) throw ValueError(fmt::format("{}: the store is closed", mPath));
    return *mStore;
}

std::shared_ptr<store::VolumeStore> Store::shared() const {
    get();
    return mStore;
}

py::dict statsDict(const store::ReadStats& s) {
    py::dict d;
    d["bytes_read"] = s.bytesRead;
    d["bricks_read"] = s.bricksRead;
    d["bricks_empty"] = s.bricksEmpty;
    return d;
}

namespace {

void checkLevel(const store::Manifest& m, int level) {
    if (level < 0 || level > m.maxLevel())
        throw ValueError(fmt::format("level {}: the store has levels 0..{}", level, m.maxLevel()));
}

/// box: None (the volume) or x0, y0, z0, x1, y1, z1 in level-0 voxels (half-open), inside the
/// volume, as `voxwall extract --box`.
Box3i boxArg(const store::Manifest& m, const py::object& box) {
    if (box.is_none()) return m.volumeBox();
    std::vector<int64_t> v;
    try {
        v = box.cast<std::vector<int64_t>>();
    } catch (const py::cast_error&) {
        throw ValueError(fmt::format("box: '{}' is not six integers x0,y0,z0,x1,y1,z1",
                                     std::string(py::str(box))));
    }
    if (v.size() != 6)
        throw ValueError(
            fmt::format("box: {} values given, six needed (x0,y0,z0,x1,y1,z1)", v.size()));
    const Box3i b{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    if (b.empty() || !m.volumeBox().contains(b))
        throw ValueError(fmt::format("box {}: must be non-empty and inside the volume {}",
                                     toString(b), toString(m.volumeBox())));
    return b;
}

/// channels: None (all), an int (that channel alone: a 3-D array) or a list of channels.
std::vector<int> channelsArg(const store::Manifest& m, const py::object& channels, bool& single) {
    const int nch = m.channelCount();
    std::vector<int> out;
    single = false;
    if (channels.is_none()) {
        for (int c = 0; c < nch; ++c) out.push_back(c);
        single = nch == 1;
        return out;
    }
    if (py::isinstance<py::int_>(channels)) {
        out.push_back(channels.cast<int>());
        single = true;
    } else {
        try {
            out = channels.cast<std::vector<int>>();
        } catch (const py::cast_error&) {
            throw ValueError(fmt::format("channels: '{}' is not a channel or a list of channels",
                                         std::string(py::str(channels))));
        }
        if (out.empty()) throw ValueError("channels: the list is empty");
    }
    for (int c : out)
        if (c < 0 || c >= nch)
            throw ValueError(fmt::format("channel {}: the store has channels 0..{}", c, nch - 1));
    return out;
}

std::vector<py::ssize_t> shapeOf(Vec3i d, int channels, bool single) {
    std::vector<py::ssize_t> s{py::ssize_t(d.z), py::ssize_t(d.y), py::ssize_t(d.x)};
    if (!single) s.push_back(channels);
    return s;
}

py::dtype dtypeOf(SampleType t) {
    return py::dtype(t == SampleType::UInt8 ? "uint8" : "uint16");
}

/// The level volume as numpy (z, y, x[, c]): its own buffer when every channel is asked for in
/// order, else the channels picked, in their order.
py::array levelArray(store::LevelVolume&& v, const std::vector<int>& pick, bool single) {
    const int nch = v.channels;
    bool all = int(pick.size()) == nch;
    for (size_t i = 0; all && i < pick.size(); ++i) all = pick[i] == int(i);
    const auto shape = shapeOf(v.dims(), int(pick.size()), single);
    if (all) return ownedArray(std::move(v.data), dtypeOf(v.sampleType), shape);
    const size_t sb = sampleBytes(v.sampleType), voxels = size_t(v.box.volume()), np = pick.size();
    std::vector<std::byte> out(voxels * np * sb);
    for (size_t i = 0; i < voxels; ++i)
        for (size_t k = 0; k < np; ++k)
            std::memcpy(&out[(i * np + k) * sb], &v.data[(i * size_t(nch) + size_t(pick[k])) * sb],
                        sb);
    return ownedArray(std::move(out), dtypeOf(v.sampleType), shape);
}

py::array readArray(Store& s, int level, const py::object& box, const py::object& channels,
                    unsigned threads) {
    const auto& st = s.get();
    const auto& m = st.manifest();
    checkLevel(m, level);
    const Box3i b = boxArg(m, box);
    bool single = false;
    const auto pick = channelsArg(m, channels, single);
    store::ReadStats stats;
    store::LevelVolume v;
    {
        py::gil_scoped_release release;
        v = st.readBox(level, b, &stats, threads);
    }
    s.lastRead = stats;
    s.totalRead += stats;
    return levelArray(std::move(v), pick, single);
}

/// Yields (level, array, stats) from `start` (the coarsest by default) down to `finest`, each
/// step reading only the next detail chunk of every brick (store/ProgressiveBox.h).
class Progressive {
  public:
    Progressive(Store& s, const py::object& box, const py::object& channels, int start, int finest)
        : mStore(s), mShared(s.shared()) {
        const auto& m = mShared->manifest();
        if (start < 0) start = m.maxLevel();
        checkLevel(m, start);
        checkLevel(m, finest);
        if (finest > start)
            throw ValueError(
                fmt::format("finest {}: must be at or below the start level {}", finest, start));
        mBox = boxArg(m, box);
        mPick = channelsArg(m, channels, mSingle);
        mStart = start;
        mFinest = finest;
    }
    py::tuple next() {
        store::ReadStats stats;
        {
            py::gil_scoped_release release;
            if (!mBoxReader) {
                mBoxReader.emplace(*mShared, mBox, mStart, &stats);
            } else {
                if (mBoxReader->level() <= mFinest) throw py::stop_iteration();
                mBoxReader->refine(&stats);
            }
        }
        mStore.lastRead = stats;
        mStore.totalRead += stats;
        store::LevelVolume copy = mBoxReader->volume();
        return py::make_tuple(mBoxReader->level(), levelArray(std::move(copy), mPick, mSingle),
                              statsDict(stats));
    }

  private:
    Store& mStore;
    std::shared_ptr<store::VolumeStore> mShared;
    Box3i mBox;
    std::vector<int> mPick;
    bool mSingle = false;
    int mStart = 0, mFinest = 0;
    std::optional<store::ProgressiveBox> mBoxReader;
};

}  // namespace

void bindStore(py::module_& mod) {
    py::class_<Store>(mod, "Store", "An open voxwall store (voxwall.open)")
        .def(py::init<const std::string&>(), py::arg("path"))
        .def_property_readonly("path", &Store::path)
        .def_property_readonly("closed", &Store::closed)
        .def("close", &Store::close, "Drop the store; every later use raises ValueError")
        .def_property_readonly(
            "dims",
            [](const Store& s) {
                const auto d = s.get().manifest().dims;
                return py::make_tuple(d.x, d.y, d.z);
            },
            "Level-0 size in voxels, x, y, z (as `voxwall info`)")
        .def_property_readonly(
            "shape",
            [](const Store& s) {
                const auto& m = s.get().manifest();
                return py::tuple(
                    py::cast(shapeOf(m.dims, m.channelCount(), m.channelCount() == 1)));
            },
            "The numpy shape of read(): z, y, x (and c for more than one channel)")
        .def_property_readonly(
            "spacing",
            [](const Store& s) {
                const auto& sp = s.get().manifest().spacing;
                return py::make_tuple(sp[0], sp[1], sp[2]);
            },
            "Voxel size x, y, z")
        .def_property_readonly(
            "dtype", [](const Store& s) { return dtypeOf(s.get().manifest().sampleType); })
        .def_property_readonly(
            "levels", [](const Store& s) { return s.get().manifest().maxLevel(); },
            "The coarsest level: levels 0..levels are stored")
        .def_property_readonly(
            "channels",
            [](const Store& s) {
                py::list out;
                for (const auto& c : s.get().manifest().channels)
                    out.append(py::make_tuple(c.name, store::colourText(c.colour)));
                return out;
            },
            "(name, '#rrggbb') per channel")
        .def_property_readonly(
            "interpretation",
            [](const Store& s) {
                return std::string(io::toString(s.get().manifest().interpretation));
            })
        .def(
            "info_json",
            [](const Store& s) { return store::summaryJson(s.get().manifest()).dump(); },
            "`voxwall info --json` as text")
        .def(
            "level_shape",
            [](const Store& s, int level) {
                const auto& m = s.get().manifest();
                checkLevel(m, level);
                return py::tuple(
                    py::cast(shapeOf(m.levelDims(level), m.channelCount(), m.channelCount() == 1)));
            },
            py::arg("level"))
        .def("read", &readArray, py::arg("level") = 0, py::arg("box") = py::none(),
             py::arg("channels") = py::none(), py::arg("threads") = 0u)
        .def(
            "read_progressive",
            [](Store& s, const py::object& box, const py::object& channels, int start, int finest) {
                return Progressive(s, box, channels, start, finest);
            },
            py::arg("box") = py::none(), py::arg("channels") = py::none(), py::arg("start") = -1,
            py::arg("finest") = 0, py::keep_alive<0, 1>())
        .def_property_readonly("last_read", [](const Store& s) { return statsDict(s.lastRead); })
        .def_property_readonly("total_read", [](const Store& s) { return statsDict(s.totalRead); });
    py::class_<Progressive>(mod, "_Progressive")
        .def("__iter__", [](Progressive& p) -> Progressive& { return p; })
        .def("__next__", &Progressive::next);
}

}  // namespace voxwall::python
