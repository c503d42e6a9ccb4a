// PresentBench.cpp — voxwall_present_bench: a render node's windowed frame with the GL backend,
// the way main drew it (render offscreen, read the RGBA32F target back, composite on the CPU,
// upload the Image into each window, box-filter the mosaic's copy on the CPU) against the
// TilePicture path (the windows share the backend's objects and draw its texture in-GPU; only
// the mosaic-size copy is read back). Alternating frames, the same tiles, view and TF.
// bench/node_windows.sh runs it under Xvfb (docs/BENCHMARKS.md).
//
//   voxwall_present_bench [--tiles N] [--size WxH] [--mosaic-div D] [--frames F] [--dims E]
//                         [--background G]
// --background: a grey level (0: black, the default background, presented by a blit; else
// the compositing shader).
// Prints one JSON line per path: median ms of the whole frame and of each step.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/core/Stopwatch.h"
#include "voxwall/display/GlfwWindow.h"
#include "voxwall/display/ImagePresenter.h"
#include "voxwall/node/TileBackends.h"
#include "voxwall/render/TileBackend.h"

namespace {

using namespace voxwall;
using namespace voxwall::display;
using namespace voxwall::render;

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Steps {
    std::vector<double> frame, draw, read, present, mosaic;
};

}  // namespace

int main(int argc, char** argv) {
    int tiles = 2, w = 1280, h = 800, div = 4, frames = 5, edge = 128;
    float grey = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--tiles")
            tiles = std::stoi(v);
        else if (a == "--size")
            std::sscanf(v.c_str(), "%dx%d", &w, &h);
        else if (a == "--mosaic-div")
            div = std::stoi(v);
        else if (a == "--frames")
            frames = std::stoi(v);
        else if (a == "--dims")
            edge = std::stoi(v);
        else if (a == "--background")
            grey = std::stof(v);
        else {
            std::cerr << "unknown option " << a << "\n";
            return 2;
        }
    }
    const Vec3i dims{edge, edge, edge};
    auto backend =
        node::makeTileBackend(Renderer::Gl, {dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}},
                              GlPlatform::Auto, /*windows=*/true);
    backend->setTransferFunction(
        TransferFunction("ramp", {{0.0, 1, 0.5, 0.2, 0.0}, {1.0, 0.2, 0.6, 1, 0.05}}));
    LevelData d;
    d.box = {{0, 0, 0}, dims};
    d.samples.resize(size_t(dims.product()));
    for (int64_t z = 0; z < edge; ++z)
        for (int64_t y = 0; y < edge; ++y)
            for (int64_t x = 0; x < edge; ++x) {
                const double dx = x - edge / 2.0, dy = y - edge / 2.0, dz = z - edge / 2.0;
                const double r = std::sqrt(dx * dx + dy * dy + dz * dz) / (edge / 2.0);
                d.samples[size_t((z * edge + y) * edge + x)] =
                    std::byte(r < 1 ? uint8_t(255 * (1 - r)) : 0);
            }
    auto volume = backend->upload(std::move(d));
    glm::dmat4 view(1.0);  // face-on, object [0,1]^2 fills the tile
    view[0][0] = view[1][1] = 2;
    view[2][2] = -2;
    view[3] = glm::dvec4(-1, -1, 1, 1);
    const std::array<float, 3> bg{grey, grey, grey};

    struct Window {
        std::unique_ptr<GlfwWindow> window;
        std::unique_ptr<ImagePresenter> presenter;
    };
    std::vector<Window> windows;
    for (int t = 0; t < tiles; ++t) {
        WindowPlacement place;
        place.share = true;
        place.position = std::array<int, 2>{0, 0};
        Window win;
        win.window = std::make_unique<GlfwWindow>(w, h, "voxwall bench tile", place);
        win.presenter = std::make_unique<ImagePresenter>();
        windows.push_back(std::move(win));
    }
    const int mw = std::max(1, w / div), mh = std::max(1, h / div);
    Steps before, after;
    uint64_t readBytes[2] = {0, 0};
    for (int f = 0; f < 2 * frames + 2; ++f) {
        const bool pictures = f % 2 == 1;  // alternate: main's path, then the pictures'
        Steps& s = pictures ? after : before;
        double draw = 0, read = 0, present = 0, mosaic = 0;
        const Readbacks rb0 = readbacks();
        const Stopwatch frame;
        std::vector<std::shared_ptr<const TilePicture>> held;
        std::vector<Image> images;
        for (int t = 0; t < tiles; ++t) {
            backend->makeCurrent();
            Stopwatch step;
            backend->begin(w, h);
            backend->draw(*volume, view, RenderParams{});
            draw += step.ms();
            step = Stopwatch();
            if (pictures)
                held.push_back(backend->picture());
            else
                images.push_back(backend->read().toImage(bg));
            read += step.ms();
        }
        for (int t = 0; t < tiles; ++t) {
            auto& win = windows[size_t(t)];
            win.window->makeCurrent();
            const Stopwatch step;
            if (pictures)
                win.presenter->present(*held[size_t(t)], bg, w, h);
            else
                win.presenter->present(images[size_t(t)], w, h);
            win.window->swapBuffers();
            present += step.ms();
        }
        for (int t = 0; t < tiles; ++t) {
            const Stopwatch step;
            const Image small =
                pictures ? held[size_t(t)]->image(bg, mw, mh) : images[size_t(t)].resized(mw, mh);
            mosaic += step.ms();
            if (small.width != mw) return 1;
        }
        const double total = frame.ms();
        if (f < 2) continue;  // warm-up: shaders compiled, targets made
        s.frame.push_back(total);
        s.draw.push_back(draw);
        s.read.push_back(read);
        s.present.push_back(present);
        s.mosaic.push_back(mosaic);
        readBytes[pictures ? 1 : 0] = readbacks().bytes - rb0.bytes;
    }
    for (int k = 0; k < 2; ++k) {
        const Steps& s = k ? after : before;
        std::cout << nlohmann::json{{"path", k ? "pictures" : "readback+upload"},
                                    {"tiles", tiles},
                                    {"size", std::to_string(w) + "x" + std::to_string(h)},
                                    {"background", grey},
                                    {"mosaic", std::to_string(mw) + "x" + std::to_string(mh)},
                                    {"frame_ms", median(s.frame)},
                                    {"draw_ms", median(s.draw)},
                                    {"read_ms", median(s.read)},
                                    {"present_ms", median(s.present)},
                                    {"mosaic_ms", median(s.mosaic)},
                                    {"read_bytes", readBytes[k]},
                                    {"renderer", backend->description()}}
                         .dump()
                  << "\n";
    }
    backend->makeCurrent();
    volume.reset();
    for (auto& win : windows) {
        win.window->makeCurrent();
        win.presenter.reset();
    }
    return 0;
}
