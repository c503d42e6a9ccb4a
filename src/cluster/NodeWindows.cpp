// NodeWindows.cpp — open, draw, swap.
#include "NodeWindows.h"

#include <cmath>

#include <fmt/format.h>

namespace voxwall::cluster {

NodeWindows::NodeWindows(const wall::Wall& wall, const std::vector<size_t>& tiles,
                         const WindowOptions& options) {
    for (size_t i : tiles) {
        const auto& t = wall.tiles[i];
        Window w;
        w.col = t.col;
        w.row = t.row;
        display::WindowPlacement place;
        place.share = true;  // with the node's GL context: its pictures are drawn in-GPU
        const auto px = wall.tileRectPx(t);
        int width = wall.tileWidthPx, height = wall.tileHeightPx;
        if (options.windowed) {
            // Where the tile sits on the wall, scaled: a node's windows side by side as its
            // monitors are, and a whole oversubscribed wall on one screen looks like the wall.
            const int x0 = int(std::lround(px.x * options.scale));
            const int y0 = int(std::lround(px.y * options.scale));
            width = std::max(1, int(std::lround(px.right() * options.scale)) - x0);
            height = std::max(1, int(std::lround(px.bottom() * options.scale)) - y0);
            place.position = std::array<int, 2>{x0, y0};
        } else {
            place.monitor = t.display;
            place.decorated = false;
        }
        w.window = std::make_unique<display::GlfwWindow>(
            width, height, fmt::format("voxwall: {} tile ({},{})", wall.name, t.col, t.row), place);
        w.presenter = std::make_unique<display::ImagePresenter>();
        mWindows.push_back(std::move(w));
    }
}

NodeWindows::~NodeWindows() {
    for (auto& w : mWindows) {
        w.window->makeCurrent();  // the presenter frees its GL objects in this context
        w.presenter.reset();
        w.window.reset();
    }
}

void NodeWindows::draw(const std::vector<TileFrame>& frames, std::array<float, 3> background) {
    for (auto& w : mWindows)
        for (const auto& f : frames)
            if (f.col == w.col && f.row == w.row) {
                w.window->makeCurrent();
                const auto size = w.window->framebufferSize();
                if (f.picture)
                    w.presenter->present(*f.picture, background, size[0], size[1]);
                else
                    w.presenter->present(f.image, size[0], size[1]);
            }
}

void NodeWindows::swap() {
    for (auto& w : mWindows) {
        w.window->makeCurrent();
        w.window->swapBuffers();
    }
    // Input belongs to the front-end's control window; these only need to stay responsive.
    if (!mWindows.empty()) mWindows.front().window->pollEvents();
}

std::vector<GLFWwindow*> NodeWindows::handles() const {
    std::vector<GLFWwindow*> out;
    for (const auto& w : mWindows) out.push_back(w.window->handle());
    return out;
}

std::string NodeWindows::description() const {
    return mWindows.empty() ? std::string("no windows") : mWindows.front().window->description();
}

}  // namespace voxwall::cluster
