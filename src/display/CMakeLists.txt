# display: what shows pictures to people: GLFW windows (an OpenGL context each), presenting a
# tile's picture in a window (in-GPU when the window shares the GL backend's objects), the
# whole-wall mosaics and the bitmap text of HUDs and legends.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
voxwall_module(NAME display DEPENDS core wall render
  PRIVATE_DEPENDS render_gl
  PRIVATE_LIBS PkgConfig::GLFW
  TEST_LIBS voxwall::render_cpu voxwall::node)
voxwall_xvfb_tests(GlfwWindow.RendersIntoAWindow GlfwWindow.AMissingMonitorIsAClearError
  TilePictureWindow.GlPictureIsDrawnInAWindowWithoutAReadback
  TilePictureWindow.CpuPictureInAWindowIsItsImage)

# voxwall_present_bench: a node's windowed GL frame, readback + upload against in-GPU pictures
# (bench/node_windows.sh, under Xvfb).
add_executable(voxwall_present_bench bench/PresentBench.cpp)
target_link_libraries(voxwall_present_bench PRIVATE voxwall::display voxwall::node
  nlohmann_json::nlohmann_json)
