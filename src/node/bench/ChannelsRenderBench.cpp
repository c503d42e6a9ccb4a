// ChannelsRenderBench.cpp — voxwall_channels_bench: render time per channel count.
// One 640 x 400 tile of a synthetic volume (one smooth blob per channel, uint8) drawn through
// TileBackend by the CPU and the GL backend, composite, jittered trilinear rays, an oblique
// orthographic view: grey (1 channel; with and without empty-space skipping, which C > 1 does
// not have), multichannel 2, 3, 4, rgb (3) and rgba (4). The cases
// are run in alternation, `--rounds` times, and each reports its median frame and its ratio to
// grey on the same backend (docs/BENCHMARKS.md).
//
//   voxwall_channels_bench [--edge N] [--rounds R] [--backends cpu,gl] [--png-dir DIR]
//
// Prints one JSON line per backend and case; --png-dir: each case's last frame as
// DIR/channels-<backend>-<case>-<C>.png (the pictures in docs/images).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/ToolMain.h"
#include "voxwall/node/TileBackends.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

namespace {

using namespace voxwall;
using namespace voxwall::render;

struct Case {
    std::string name;
    Interpretation interp;
    int channels;
    bool skip = true;  ///< empty-space skipping
};

std::vector<std::byte> blobs(int edge, int nch) {
    std::vector<std::byte> v(size_t(edge) * size_t(edge) * size_t(edge) * size_t(nch));
    size_t i = 0;
    for (int z = 0; z < edge; ++z)
        for (int y = 0; y < edge; ++y)
            for (int x = 0; x < edge; ++x)
                for (int c = 0; c < nch; ++c) {
                    const double a = 2.0 * M_PI * c / nch, r = 0.2 * edge;
                    const double cx = 0.5 * edge + r * std::cos(a),
                                 cy = 0.5 * edge + r * std::sin(a);
                    const double d2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy) +
                                       (z - 0.5 * edge) * (z - 0.5 * edge)) /
                                      (0.09 * edge * edge);
                    v[i++] = std::byte(uint8_t(std::lround(230.0 * std::exp(-d2))));
                }
    return v;
}

ChannelSettings settingsFor(const Case& k) {
    ChannelSettings cs;
    cs.interpretation = k.interp;
    const std::array<float, 3> colours[] = {{0, 1, 0}, {1, 0, 1}, {0, 1, 1}, {1, 1, 0}};
    if (k.interp == Interpretation::Multichannel)
        for (int c = 0; c < k.channels; ++c) {
            ChannelStyle s;
            s.name = "c" + std::to_string(c);
            s.colour = colours[c];
            s.tf = channelRamp(colours[c]);
            s.tf.scaleOpacity(0.3);
            s.tf.setWindow(20, 230);
            cs.channels.push_back(s);
        }
    return cs;
}

int run(int argc, char** argv) {
    int edge = 160, rounds = 5;
    std::string pngDir;
    std::vector<Renderer> backends{Renderer::Cpu, Renderer::Gl};
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--edge")
            edge = std::stoi(next());
        else if (a == "--png-dir")
            pngDir = next();
        else if (a == "--rounds")
            rounds = std::max(1, std::stoi(next()));
        else if (a == "--backends") {
            const std::string b = next();
            backends.clear();
            if (b.find("cpu") != std::string::npos) backends.push_back(Renderer::Cpu);
            if (b.find("gl") != std::string::npos) backends.push_back(Renderer::Gl);
        } else
            throw std::runtime_error("unknown argument " + a);
    }
    const std::vector<Case> cases{
        {"grey", Interpretation::Grey, 1},
        {"grey, no skipping", Interpretation::Grey, 1, false},
        {"multichannel", Interpretation::Multichannel, 2},
        {"multichannel", Interpretation::Multichannel, 3},
        {"rgb", Interpretation::Rgb, 3},
        {"multichannel", Interpretation::Multichannel, 4},
        {"rgba", Interpretation::Rgba, 4},
        {"multichannel, no skipping", Interpretation::Multichannel, 2, false},
        {"rgba, no skipping", Interpretation::Rgba, 4, false}};
    const int w = 640, h = 400;
    const Vec3i dims{edge, edge, edge};
    view::ViewParams vp;
    vp.rotateDeg = {30, -35, 10};
    wall::Wall wall;  // one 640 x 400 tile
    wall.name = "bench";
    wall.columns = wall.rows = 1;
    wall.tileWidthPx = w;
    wall.tileHeightPx = h;
    wall.tileWidthM = w * 1e-3;
    wall.tileHeightM = h * 1e-3;
    wall.nodes.push_back({"localhost"});
    wall.tiles.push_back({0, 0, 0, "localhost", 0, std::nullopt});
    wall.validate("bench wall");
    const auto m = view::tileView(wall, vp, {1, 1, 1}, 0, 0).objectToClip;
    RenderParams p;
    p.jitter = true;
    TransferFunction tf("ramp", {{0.0, 1, 1, 1, 0}, {1.0, 1, 1, 1, 0.5f}});
    tf.setWindow(20, 230);

    for (Renderer r : backends) {
        struct Held {
            std::unique_ptr<TileBackend> backend;
            std::unique_ptr<TileVolume> volume;
        };
        std::vector<Held> held;
        for (const Case& k : cases) {
            VolumeInfo info{dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}, k.channels};
            Held hd{node::makeTileBackend(r, info), nullptr};
            hd.backend->makeCurrent();
            hd.backend->setTransferFunction(tf);
            hd.backend->setChannels(settingsFor(k));
            auto samples = blobs(edge, k.channels);
            // The map of 16^3 cells (a range per channel) the node engine has from its bricks.
            hd.backend->setEmptySpaceMap(std::make_shared<EmptySpaceMap>(
                EmptySpaceMap::fromSamples(dims, SampleType::UInt8, samples, 16, k.channels)));
            hd.volume = hd.backend->upload(
                LevelData{0, {{0, 0, 0}, dims}, SampleType::UInt8, k.channels, std::move(samples)});
            held.push_back(std::move(hd));
        }
        std::vector<std::vector<double>> ms(cases.size());
        for (int round = -1; round < rounds; ++round)  // round -1: warm-up (shader compiles)
            for (size_t c = 0; c < cases.size(); ++c) {
                TileBackend& b = *held[c].backend;
                b.makeCurrent();
                const auto t0 = std::chrono::steady_clock::now();
                RenderParams pc = p;
                pc.emptySpaceSkipping = cases[c].skip;
                b.begin(w, h);
                b.draw(*held[c].volume, m, pc);
                const FloatImage img = b.read();
                if (round == rounds - 1 && !pngDir.empty()) {
                    std::string name = cases[c].name;
                    std::replace(name.begin(), name.end(), ' ', '-');
                    std::replace(name.begin(), name.end(), ',', '-');
                    writePng(pngDir + "/channels-" + std::string(rendererName(r)) + "-" + name +
                                 "-" + std::to_string(cases[c].channels) + ".png",
                             img.toImage());
                }
                const auto t1 = std::chrono::steady_clock::now();
                if (round >= 0)
                    ms[c].push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        const double grey = median(ms[0]);
        for (size_t c = 0; c < cases.size(); ++c) {
            nlohmann::json j;
            j["backend"] = std::string(rendererName(r));
            j["device"] = held[c].backend->description();
            j["case"] = cases[c].name;
            j["channels"] = cases[c].channels;
            j["tile"] = "640x400";
            j["volume"] = std::to_string(edge) + "^3 uint8";
            j["median_ms"] = std::round(median(ms[c]) * 10) / 10;
            j["vs_grey"] = std::round(median(ms[c]) / grey * 100) / 100;
            std::printf("%s\n", j.dump().c_str());
        }
        std::fflush(stdout);
        // GL backends stay alive until exit: destroying one EglContext terminates the EGL
        // display that the others share (EglContext.cpp).
        if (r == Renderer::Gl)
            for (Held& hd : held) {
                (void)hd.volume.release();
                (void)hd.backend.release();
            }
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    return voxwall::toolMain("voxwall_channels_bench", argc, argv, run);
}
