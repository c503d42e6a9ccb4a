// CpuRenderBench.cpp — voxwall_cpu_bench: one tile of a raw volume drawn by the CPU ray caster
// (CpuRayCaster) with the view, TF and sampling `voxwall render` uses, timed. bench/render.sh
// and bench/view.sh run it beside `voxwall render` and VTK (docs/BENCHMARKS.md).
//
//   voxwall_cpu_bench --raw F --dims X,Y,Z [--spacing X,Y,Z] [--type uint8|uint16] --tf TF
//                     --wall WALL.json [--col C --row R] [--mode composite|mip|iso]
//                     [--repeat N] [--threads T] [--scalar] [--no-skip] [--jitter]
//                     [--png OUT] [--tf-out TF.json] [--zoom Z] [--rotate X,Y,Z] [--perspective]
//                     [--all-tiles] [--tile-size WxH]
//                     [--channels C [--interp rgb|rgba|multichannel] [--window LO,HI] [--tint]]
// --wall takes a file or a preset; --all-tiles draws every tile of the wall per frame (at
// --tile-size, e.g. the viewer's window scale), the viewer's whole-wall fallback frame. Empty
// space is leapt over with the volume's CellMap, as the CPU backend keeps one per uploaded level
// volume; its scan of the samples is part of the first frame (first_frame_ms).
// --channels C: the raw file holds C interleaved channels (Channels.h): rgba (C = 4) and rgb
// (C = 3) by default, their colour window --window (default the sample type's range);
// multichannel otherwise, every channel shown through --tf (over --window where given);
// --tint: channel c's TF colours times red, green, blue in turn (c % 3), distinct colours whose
// additive sum cannot reach white.
//
// Prints one JSON line: median and fastest frame ms, the median frame's CPU time (cpu_ms, every
// thread: the figure that holds under load), samples per frame, samples/s per thread and per
// CPU second, the SIMD target, and resident bytes (VmRSS) with the volume loaded and after
// rendering.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/ToolMain.h"
#include "voxwall/render/Channels.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/cpu/CellMap.h"
#include "voxwall/render/cpu/CpuRayCaster.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace {

using namespace voxwall;

/// CPU time of every thread of this process (all cores together), seconds.
double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

uint64_t residentBytes() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
    return 0;
}

std::vector<double> triple(const std::string& s) {
    std::vector<double> v;
    std::stringstream in(s);
    std::string part;
    while (std::getline(in, part, ',')) v.push_back(std::stod(part));
    if (v.size() != 3) throw std::runtime_error("expected X,Y,Z: " + s);
    return v;
}

/// The command line, parsed.
struct Args {
    std::string raw, tfName = "gray", wallPath, png, type = "uint8", modeName = "composite";
    std::vector<double> dimsD, spacing{1, 1, 1};
    int repeat = 5, col = 0, row = 0;
    unsigned threads = 0;
    bool scalar = false, skip = true, jitter = false;
    std::string tfOut;
    bool allTiles = false;
    int tileW = 0, tileH = 0;
    int channels = 1;
    std::string interpName;
    bool tint = false;
    std::vector<double> colourWindow;
    view::ViewParams viewParams;
};

// A flag's value "A<sep>B" as its two parts; `form` names the expected form for the message.
std::pair<std::string, std::string> splitPair(const std::string& flag, const char* form,
                                              const std::string& v, char sep) {
    const auto at = v.find(sep);
    if (at == std::string::npos) throw std::runtime_error(flag + " " + form + ": " + v);
    return {v.substr(0, at), v.substr(at + 1)};
}

Args parseArgs(int argc, char** argv) {
    Args o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--raw")
            o.raw = next();
        else if (a == "--dims")
            o.dimsD = triple(next());
        else if (a == "--spacing")
            o.spacing = triple(next());
        else if (a == "--type")
            o.type = next();
        else if (a == "--tf")
            o.tfName = next();
        else if (a == "--wall")
            o.wallPath = next();
        else if (a == "--col")
            o.col = std::stoi(next());
        else if (a == "--row")
            o.row = std::stoi(next());
        else if (a == "--mode")
            o.modeName = next();
        else if (a == "--repeat")
            o.repeat = std::max(1, std::stoi(next()));
        else if (a == "--threads")
            o.threads = unsigned(std::stoi(next()));
        else if (a == "--png")
            o.png = next();
        else if (a == "--scalar")
            o.scalar = true;
        else if (a == "--no-skip")
            o.skip = false;
        else if (a == "--all-tiles")
            o.allTiles = true;
        else if (a == "--tile-size") {
            const auto [w, h] = splitPair(a, "WxH", next(), 'x');
            o.tileW = std::stoi(w);
            o.tileH = std::stoi(h);
        } else if (a == "--zoom")
            o.viewParams.zoom = std::stod(next());
        else if (a == "--rotate") {
            const auto r = triple(next());
            o.viewParams.rotateDeg = {r[0], r[1], r[2]};
        } else if (a == "--perspective")
            o.viewParams.projection = view::Projection::Perspective;
        else if (a == "--jitter")
            o.jitter = true;
        else if (a == "--tf-out")
            o.tfOut = next();
        else if (a == "--channels")
            o.channels = std::stoi(next());
        else if (a == "--interp")
            o.interpName = next();
        else if (a == "--tint")
            o.tint = true;
        else if (a == "--window") {
            const auto [lo, hi] = splitPair(a, "LO,HI", next(), ',');
            o.colourWindow = {std::stod(lo), std::stod(hi)};
        } else
            throw std::runtime_error("unknown argument " + a);
    }
    if (o.raw.empty() || o.dimsD.empty() || o.wallPath.empty())
        throw std::runtime_error("--raw, --dims and --wall are required");
    if (o.channels < 1 || o.channels > render::kMaxDrawnChannels)
        throw std::runtime_error("--channels: 1 to 16");
    return o;
}

int run(int argc, char** argv) {
    const Args o = parseArgs(argc, argv);
    const Vec3i dims{int64_t(o.dimsD[0]), int64_t(o.dimsD[1]), int64_t(o.dimsD[2])};
    const SampleType st = o.type == "uint16" ? SampleType::UInt16 : SampleType::UInt8;
    const uint64_t rss0 = residentBytes();
    std::vector<std::byte> samples(size_t(dims.product()) * sampleBytes(st) * size_t(o.channels));
    {
        std::ifstream in(o.raw, std::ios::binary);
        in.read(reinterpret_cast<char*>(samples.data()), std::streamsize(samples.size()));
        if (!in) throw std::runtime_error(o.raw + ": shorter than the given dims");
    }
    const uint64_t rssLoaded = residentBytes();

    render::RenderParams p;
    p.method = render::Method::Raycast;
    const auto mode = render::parseMode(o.modeName);
    if (!mode) throw std::runtime_error("unknown mode " + o.modeName);
    p.mode = *mode;
    p.emptySpaceSkipping = o.skip;
    p.jitter = o.jitter;
    const wall::Wall wall = wall::Wall::resolve(o.wallPath);
    const glm::dvec3 extent =
        glm::dvec3(dims.x, dims.y, dims.z) * glm::dvec3(o.spacing[0], o.spacing[1], o.spacing[2]);
    // The tiles drawn per frame: one, or every tile of the wall (the viewer's fallback frame).
    std::vector<glm::dmat4> views;
    if (o.allTiles) {
        for (int r = 0; r < wall.rows; ++r)
            for (int cl = 0; cl < wall.columns; ++cl)
                views.push_back(view::tileView(wall, o.viewParams, extent, cl, r).objectToClip);
    } else {
        views.push_back(view::tileView(wall, o.viewParams, extent, o.col, o.row).objectToClip);
    }

    uint32_t lo = 0xffffffffu, hi = 0;
    auto range = [&](const auto* v, size_t n) {
        for (size_t i = 0; i < n; ++i)
            lo = std::min(lo, uint32_t(v[i])), hi = std::max(hi, uint32_t(v[i]));
    };
    if (st == SampleType::UInt8)
        range(reinterpret_cast<const uint8_t*>(samples.data()), samples.size());
    else
        range(reinterpret_cast<const uint16_t*>(samples.data()), samples.size() / 2);
    render::VolumeInfo info{dims,
                            glm::dvec3(o.spacing[0], o.spacing[1], o.spacing[2]),
                            st,
                            {double(lo), double(hi)},
                            o.channels};
    if (st != SampleType::UInt8 && o.channels == 1) info.valueRange = {0, 65535};
    ThreadPool pool(o.threads);
    render::CpuRayCaster caster(info, &pool);
    caster.setTransferFunction(render::TransferFunction::resolve(o.tfName));
    caster.setSimd(!o.scalar);
    if (o.channels > 1) {
        render::ChannelSettings cs;
        const auto parsed =
            render::parseInterpretation(o.interpName.empty() ? (o.channels == 4   ? "rgba"
                                                                : o.channels == 3 ? "rgb"
                                                                                  : "multichannel")
                                                             : o.interpName);
        if (!parsed || *parsed == render::Interpretation::Grey)
            throw std::runtime_error("--interp rgb|rgba|multichannel");
        cs.interpretation = *parsed;
        cs.window = o.colourWindow.empty()
                        ? std::array<double, 2>{0, double(sampleMax(st))}
                        : std::array<double, 2>{o.colourWindow[0], o.colourWindow[1]};
        if (cs.interpretation == render::Interpretation::Multichannel)
            for (int ch = 0; ch < o.channels; ++ch) {
                render::ChannelStyle style;
                style.tf = caster.transferFunction();
                if (o.tint) {  // the LUT's entries as points, colours times the primary
                    std::vector<render::TransferFunction::Point> pts;
                    const auto& lut = style.tf.lut();
                    for (size_t i = 0; i < lut.size(); ++i)
                        pts.push_back({double(i) / double(lut.size() - 1),
                                       ch % 3 == 0 ? lut[i][0] : 0.0f,
                                       ch % 3 == 1 ? lut[i][1] : 0.0f,
                                       ch % 3 == 2 ? lut[i][2] : 0.0f, lut[i][3]});
                    style.tf = render::TransferFunction("tinted", std::move(pts));
                }
                const auto win = render::windowOf(info, style.tf);
                if (o.colourWindow.empty())
                    style.tf.setWindow(win[0], win[1]);
                else
                    style.tf.setWindow(o.colourWindow[0], o.colourWindow[1]);
                cs.channels.push_back(style);
            }
        caster.setChannels(cs);
    }
    if (!o.tfOut.empty()) {
        const auto win = render::windowOf(info, caster.transferFunction());
        std::ofstream(o.tfOut) << caster.transferFunction().toParaView(win[0], win[1]).dump(1)
                               << "\n";
    }
    // The volume's own empty-space cells, as TileBackend makes them at upload (their scan of the
    // samples happens in the first frame, with the TF's distances).
    render::CellMap cells(dims, st, samples, pool, o.channels);
    const auto level = render::placeLevel(st, 0, {{0, 0, 0}, dims}, dims);
    const int w = o.tileW > 0 ? o.tileW : wall.tileWidthPx,
              h = o.tileH > 0 ? o.tileH : wall.tileHeightPx;
    render::FloatImage img{w, h, {}};
    std::vector<double> ms, cpuMs;
    double firstMs = 0;  // the first frame also builds the LUT's tables and the cells' distances
    uint64_t frameSamples = 0;
    for (int r = 0; r <= o.repeat; ++r) {  // the first frame builds the tables
        frameSamples = 0;
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpuSeconds();
        for (const auto& m : views) {
            img.rgba.assign(size_t(w) * size_t(h) * 4, 0.0f);
            caster.render(level, samples, m, p, img, &cells);
            frameSamples += caster.lastSampleCount();
        }
        const auto t1 = std::chrono::steady_clock::now();
        const double c1 = cpuSeconds();
        if (r == 0) firstMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
        if (r > 0) {
            ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            cpuMs.push_back((c1 - c0) * 1000.0);
        }
    }
    const uint64_t rssAfter = residentBytes();
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    if (!o.png.empty()) render::writePng(o.png, img.toImage());
    const double sps = double(frameSamples) / (median / 1000.0);
    std::sort(cpuMs.begin(), cpuMs.end());
    const double cpuMedian = cpuMs[cpuMs.size() / 2];
    nlohmann::json out{{"ms", median},
                       {"min_ms", sorted.front()},
                       {"frames_ms", ms},
                       {"cpu_ms", cpuMedian},
                       {"first_frame_ms", firstMs},
                       {"samples", frameSamples},
                       {"samples_per_cpu_s", double(frameSamples) / (cpuMedian / 1000.0)},
                       {"tiles", views.size()},
                       {"fps", 1000.0 / median},
                       {"threads", pool.size()},
                       {"samples_per_s_per_thread", sps / double(pool.size())},
                       {"simd", o.scalar ? "scalar" : render::CpuRayCaster::simdTarget()},
                       {"data_bytes", samples.size()},
                       {"rss_before_load", rss0},
                       {"rss_loaded", rssLoaded},
                       {"rss_after_render", rssAfter},
                       {"image_bytes", img.rgba.size() * sizeof(float)}};
    std::cout << out.dump() << std::endl;
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    return voxwall::toolMain("voxwall_cpu_bench", argc, argv, run, 2);
}
