# viewer: the interactive `voxwall view` — window loop, trackball, input scripts and HUD, over a
# node::FrameTransport (a LocalTransport on one machine; the app hands it the MPI one under
# mpirun). GL only through the render module; GLFW only for input events on its window.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
voxwall_module(NAME viewer DEPENDS core wall store view render display node remote
  LIBS nlohmann_json::nlohmann_json PRIVATE_LIBS PkgConfig::GLFW Threads::Threads)
