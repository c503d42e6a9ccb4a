# viewer: the interactive `voxwall view` — window loop, trackball, input scripts, the refinement
# clock and the background tile loader (ProgressiveBox, BrickCache, prefetch). GL only through
# the render module; GLFW only for input events on the render module's window.
voxwall_module(NAME viewer DEPENDS core view render store cluster
  LIBS nlohmann_json::nlohmann_json Threads::Threads)
