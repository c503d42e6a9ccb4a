// NodeWindows.h — a render node's windows for `voxwall view` on a cluster: one per tile it
// drives, fullscreen on the monitor the wall file names for the tile (its `display`), or, with
// --windowed, plain windows laid out where the tiles sit on the wall, scaled, for testing a
// wall on one screen.
//
// The node renders each tile into a render target of its backend (NodeRenderer); each frame's
// pictures are drawn into the windows' back buffers before the swap barrier and shown by swap()
// after it, so every monitor of the wall changes in the same instant (paper 5.2). The windows
// share objects with the node's GL context (NodeConfig::windows: a hidden sharing window), so a
// GL picture goes from its texture to the window in-GPU, no readback; a CPU picture is one
// texture upload per window and frame.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "NodeNames.h"
#include "voxwall/cluster/ClusterRender.h"
#include "voxwall/display/GlfwWindow.h"
#include "voxwall/display/ImagePresenter.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::cluster {

class NodeWindows {
  public:
    /// RuntimeError (naming the display) when a window cannot be opened.
    NodeWindows(const wall::Wall& wall, const std::vector<size_t>& tiles,
                const WindowOptions& options);
    ~NodeWindows();
    NodeWindows(const NodeWindows&) = delete;
    NodeWindows& operator=(const NodeWindows&) = delete;

    /// Draws each tile's picture (TileFrame::picture, else ::image) over `background` into its
    /// window's back buffer, scaled to the window.
    void draw(const std::vector<TileFrame>& frames, std::array<float, 3> background = {0, 0, 0});
    /// Shows what draw() drew, in every window; then handles the windows' events.
    void swap();
    std::string description() const;
    /// The GLFW windows, in the order of the tiles given (for tests).
    std::vector<GLFWwindow*> handles() const;

  private:
    struct Window {
        int col = 0, row = 0;
        std::unique_ptr<display::GlfwWindow> window;
        std::unique_ptr<display::ImagePresenter> presenter;
    };
    std::vector<Window> mWindows;
};

}  // namespace voxwall::cluster
