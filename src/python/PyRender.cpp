// PyRender.cpp — voxwall.plan and voxwall.render: a store on a wall, through the engine
// `voxwall render` runs (node::NodeRenderer: the plan, the progressive tile loads, the tile
// backend), one still frame waiting for every tile's final level, so that the pixels are the
// tile PNGs' and the mosaic wall.png's. Nothing is written; the GIL is released while it draws.
//
// makeRequest is the one place where the keyword arguments become the engine's job description.
#include <fmt/format.h>

#include <cmath>

#include "PyCommon.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/display/WallMosaic.h"
#include "voxwall/node/FrameState.h"
#include "voxwall/node/Job.h"
#include "voxwall/node/NodeRenderer.h"
#include "voxwall/node/RenderBounds.h"
#include "voxwall/render/Image.h"
#include "voxwall/view/PlanJson.h"
#include "voxwall/view/WallPlan.h"

namespace voxwall::python {
namespace {

template <class T>
std::optional<T> opt(const py::dict& d, const char* key) {
    if (!d.contains(key) || d[key].is_none()) return std::nullopt;
    return d[key].cast<T>();
}

/// The wall by preset name or file; size=(w, h) gives a one-tile wall that many pixels (square
/// pixels, the tile's width in metres kept).
wall::Wall wallArg(const py::dict& d) {
    auto w = wall::Wall::resolve(opt<std::string>(d, "wall").value_or("desktop"));
    if (const auto size = opt<std::vector<int>>(d, "size")) {
        if (size->size() != 2 || (*size)[0] < 1 || (*size)[1] < 1 || (*size)[0] > 16384 ||
            (*size)[1] > 16384)
            throw ValueError("size: must be (width, height) in pixels, each 1..16384");
        if (w.tiles.size() != 1)
            throw ValueError(fmt::format(
                "size: the {} wall has {} tiles; size is for a one-tile wall (use scale)", w.name,
                w.tiles.size()));
        w.tileWidthPx = (*size)[0];
        w.tileHeightPx = (*size)[1];
        w.tileHeightM = w.tileWidthM * double((*size)[1]) / double((*size)[0]);
        w.validate("size");
    }
    return w;
}

view::ViewParams viewArg(const py::dict& d) {
    const auto text = opt<std::string>(d, "view_json");
    if (!text) return {};
    // The --view file's text (or a dict's), read as the command reads one, then the flags
    // (rotate, zoom, pan, projection) over it.
    const auto where = opt<std::string>(d, "view_where").value_or("view");
    nlohmann::json j = parseJson(*text, where, kJsonHandWritten);
    if (const auto over = opt<std::string>(d, "view_overrides")) {
        const auto o = parseJson(*over, "view", kJsonSmall);
        if (!o.empty()) {
            if (!j.is_object()) throw FormatError(fmt::format("{}: not a JSON object", where));
            j.update(o);
        }
    }
    auto v = view::ViewParams::fromJson(j, where);
    v.validate("view");
    return v;
}

view::PlanOptions planArg(const py::dict& d) {
    view::PlanOptions o;
    if (const auto b = opt<uint64_t>(d, "budget")) {
        if (*b == 0) throw ValueError("budget: must be a positive voxel count");
        o.budget = *b;
    }
    if (const auto lod = opt<std::string>(d, "lod")) {
        if (*lod == "budget")
            o.lod = view::PlanOptions::Budget;
        else if (*lod == "screen")
            o.lod = view::PlanOptions::Screen;
        else
            throw ValueError(fmt::format("lod: '{}' is not budget or screen", *lod));
    }
    return o;
}

/// A preset or file, or an N x 4 table of RGBA in [0, 1] over the window (tf_range).
render::TransferFunction tfArg(const py::dict& d) {
    render::TransferFunction tf;
    if (d.contains("tf_table") && !d["tf_table"].is_none()) {
        const auto t =
            py::array_t<double, py::array::c_style | py::array::forcecast>(d["tf_table"]);
        if (t.ndim() != 2 || t.shape(1) != 4 || t.shape(0) < 2 || t.shape(0) > 65536)
            throw ValueError("tf: a table must be N x 4 (RGBA in [0, 1]), N in 2..65536");
        std::vector<render::TransferFunction::Point> pts;
        const auto n = t.shape(0);
        for (py::ssize_t i = 0; i < n; ++i) {
            for (int c = 0; c < 4; ++c)
                if (!(t.at(i, c) >= 0 && t.at(i, c) <= 1))
                    throw ValueError(fmt::format("tf: table row {} has a value outside [0, 1]", i));
            pts.push_back({double(i) / double(n - 1), float(t.at(i, 0)), float(t.at(i, 1)),
                           float(t.at(i, 2)), float(t.at(i, 3))});
        }
        tf = render::TransferFunction("numpy", std::move(pts));
    } else {
        tf = render::TransferFunction::resolve(opt<std::string>(d, "tf").value_or("mri"));
    }
    if (const auto w = opt<std::vector<double>>(d, "window")) {
        if (w->size() != 2 || !((*w)[1] > (*w)[0]))
            throw ValueError("window: must be (lo, hi) with lo < hi, in stored values");
        tf.setWindow((*w)[0], (*w)[1]);
    }
    if (const auto o = opt<double>(d, "opacity")) {
        if (!(*o >= 0)) throw ValueError("opacity: must be >= 0");
        if (*o != 1.0) tf.scaleOpacity(*o);
    }
    return tf;
}

/// The channels shown and their windows (a multichannel store's; as --channels, --blend and
/// --channel-window).
void channelsArg(const py::dict& d, const store::Manifest& m, const std::string& storeName,
                 node::Job& job) {
    const int nch = m.channelCount();
    const bool multi = m.interpretation == io::Interpretation::Multichannel;
    auto refuse = [&](const char* what) {
        throw ValueError(fmt::format(
            "{}: {} picks channels of a multichannel store; this store is {} ({} channel{})",
            storeName, what, io::toString(m.interpretation), nch, nch == 1 ? "" : "s"));
    };
    auto shown = opt<std::vector<int>>(d, "channels");
    if (!shown && job.view.channels) shown = job.view.channels;
    if (shown) {
        if (!multi) refuse("channels");
        job.channels.visible = 0;
        for (int k : *shown) {
            if (k < 0 || k >= nch)
                throw ValueError(
                    fmt::format("{}: channels: channel {} is not in the store (channels 0..{})",
                                storeName, k, nch - 1));
            job.channels.visible |= 1u << k;
        }
        if (!shown->empty()) job.channels.active = shown->front();
    }
    auto blend = opt<std::string>(d, "blend");
    if (!blend && job.view.blend) blend = job.view.blend;
    if (blend) {
        const auto b = render::parseBlend(*blend);
        if (!b) throw ValueError(fmt::format("blend: '{}' is not additive or max", *blend));
        job.channels.blend = *b;
    }
    if (const auto w = opt<std::map<int, std::vector<double>>>(d, "channel_windows")) {
        if (!multi) refuse("channel_windows");
        for (const auto& [k, lohi] : *w) {
            if (k < 0 || k >= nch)
                throw ValueError(fmt::format(
                    "{}: channel_windows: channel {} is not in the store (channels 0..{})",
                    storeName, k, nch - 1));
            if (lohi.size() != 2 || !(lohi[0] < lohi[1]))
                throw ValueError(
                    fmt::format("channel_windows: channel {}: must be (lo, hi) with lo < hi", k));
            job.channelWindows.push_back({k, lohi[0], lohi[1]});
        }
    }
}

/// The request `voxwall render STORE ...` makes of the same arguments (node/Job.h).
node::RenderRequest makeRequest(const Store& s, const py::dict& d) {
    node::RenderRequest request;
    auto& job = request.job;
    const auto& m = s.get().manifest();
    job.storeDir = s.path();
    job.wall = wallArg(d);
    job.view = viewArg(d);
    job.plan = planArg(d);
    job.tf = tfArg(d);
    auto& o = job;
    const double scale = opt<double>(d, "scale").value_or(1.0);
    if (!(scale > 0 && scale <= 4))
        throw ValueError(fmt::format("scale: {} is not in (0, 4]", scale));
    o.scale = scale;
    const auto method = opt<std::string>(d, "method").value_or("raycast");
    const auto pm = render::parseMethod(method);
    if (!pm) throw ValueError(fmt::format("method: '{}' is not slice or raycast", method));
    o.params.method = *pm;
    const auto mode = opt<std::string>(d, "mode").value_or("composite");
    const auto pmode = render::parseMode(mode);
    if (!pmode) throw ValueError(fmt::format("mode: '{}' is not composite, mip or iso", mode));
    o.params.mode = *pmode;
    const auto samples = opt<double>(d, "samples").value_or(2.0);
    if (!(samples > 0 && samples <= 16))
        throw ValueError(fmt::format("samples: {} is not in (0, 16]", samples));
    o.params.samplesPerVoxel = samples;
    if (const auto bg = opt<std::vector<double>>(d, "background")) {
        if (bg->size() != 3 ||
            !std::all_of(bg->begin(), bg->end(), [](double v) { return v >= 0 && v <= 1; }))
            throw ValueError("background: must be three values (r, g, b) in [0, 1]");
        o.params.background = {float((*bg)[0]), float((*bg)[1]), float((*bg)[2])};
    }
    o.fallbackOnly = opt<bool>(d, "fallback").value_or(false);
    if (const auto tiles = opt<std::vector<std::pair<int, int>>>(d, "tiles"))
        for (const auto& [col, row] : *tiles) {
            if (!job.wall.findTile(col, row))
                throw ValueError(
                    fmt::format("tiles: ({},{}) is not a tile of the {} wall ({} x {})", col, row,
                                job.wall.name, job.wall.columns, job.wall.rows));
            request.outputs.tiles.emplace_back(col, row);
        }
    const auto renderer = opt<std::string>(d, "renderer").value_or("cpu");
    if (const auto r = enumValue(render::kRendererNames, renderer))
        request.node.renderer = *r;
    else
        throw ValueError(fmt::format("renderer: '{}' is not cpu, gl or auto", renderer));
    if (const auto iso = opt<double>(d, "iso")) {
        const double vmax = sampleMax(m.sampleType);
        if (!(*iso >= 0 && *iso <= vmax))
            throw ValueError(fmt::format("iso: {} is outside the stored values 0..{}", *iso, vmax));
        o.params.iso = *iso / vmax;
    }
    channelsArg(d, m, s.path(), job);
    request.outputs.writeTiles = false;
    // As the command: the frame's images must fit in memory before any work starts.
    std::string limitedBy;
    const uint64_t usable = node::usableMemory(&limitedBy);
    node::checkFrameMemory(job.wall, job.scale, request.outputs.tiles, usable, limitedBy);
    return request;
}

py::array imageArray(render::Image&& img) {
    std::vector<std::byte> bytes(img.rgba.size());
    std::memcpy(bytes.data(), img.rgba.data(), bytes.size());
    return ownedArray(std::move(bytes), py::dtype("uint8"),
                      {py::ssize_t(img.height), py::ssize_t(img.width), 4});
}

/// One still frame of the node engine over every tile picked: what `voxwall render` draws.
py::object renderStore(const Store& s, const py::dict& d) {
    const auto request = makeRequest(s, d);
    const auto& job = request.job;
    const bool perTile = opt<bool>(d, "per_tile").value_or(false);
    auto st = s.shared();
    std::vector<node::TileFrame> tiles;
    render::Image mosaicImage;
    {
        py::gil_scoped_release release;
        node::NodeRenderer node(
            *st, job,
            node::nodeConfig(request, node::pickedTiles(job.wall, request.outputs.tiles)));
        node::FrameState state;
        state.view = job.view;
        state.interacting = job.fallbackOnly;
        state.waitForLoads = !state.interacting;
        state.targetLevel = state.interacting ? node.fallbackLevel() : 0;
        state.tf = job.tf;
        state.channels = job.channels;
        tiles = node.renderFrame(state);
        if (!perTile && job.wall.tiles.size() > 1) {
            display::WallMosaic mosaic(job.wall, job.scale, request.outputs.mosaicWidth);
            for (const auto& t : tiles) mosaic.place(t.col, t.row, t.image, t.level);
            mosaicImage = mosaic.wallImage();
        }
    }
    if (perTile) {
        py::dict out;
        for (auto& t : tiles) out[py::make_tuple(t.col, t.row)] = imageArray(std::move(t.image));
        return out;
    }
    if (job.wall.tiles.size() == 1) return imageArray(std::move(tiles.at(0).image));
    return imageArray(std::move(mosaicImage));
}

py::str planStore(const Store& s, const py::dict& d) {
    const auto w = wallArg(d);
    const auto v = viewArg(d);
    const auto o = planArg(d);
    const auto& m = s.get().manifest();
    const auto plan = view::planWall(s.get().index(), w, v, o);
    return view::planJson(s.path(), m, w, v, plan).dump();
}

}  // namespace

void bindRender(py::module_& m) {
    m.def("_render", &renderStore, py::arg("store"), py::arg("options"));
    m.def("_plan", &planStore, py::arg("store"), py::arg("options"));
    m.def(
        "_read_png",
        [](const std::string& path) {
            render::Image img;
            {
                py::gil_scoped_release release;
                img = render::readPng(path);
            }
            return imageArray(std::move(img));
        },
        py::arg("path"), "A PNG as an (h, w, 4) uint8 array (as the renderer's images)");
    m.attr("TF_PRESETS") = render::TransferFunction::presetNames();
    m.attr("WALL_PRESETS") = wall::Wall::presetNames();
}

}  // namespace voxwall::python
