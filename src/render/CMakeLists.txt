# render: the only module that touches OpenGL (4.5 core through libepoxy; EGL headless, GLFW
# windows). Shaders are C++ raw strings in Shaders.h, so the library is self-contained.
find_package(glm CONFIG REQUIRED)
find_package(PNG REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
# Google Highway: the CPU ray caster's SIMD loop, one build per x86 target, picked at run time.
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
# Level volumes come in as render::LevelData (TileBackend.h): render never includes a store
# header. Its tests (white-box) build views, stores and walls: view (and through it store, io).
voxwall_module(NAME render DEPENDS core wall
  LIBS glm::glm nlohmann_json::nlohmann_json
  PRIVATE_LIBS PkgConfig::EPOXY PkgConfig::GLFW PNG::PNG PkgConfig::HWY
  TEST_LIBS voxwall::view)
voxwall_xvfb_tests(GlfwWindow.RendersIntoAWindow GlfwWindow.AMissingMonitorIsAClearError)

# voxwall_cpu_bench: the CPU ray caster timed on one tile (bench/render.sh, bench/view.sh).
add_executable(voxwall_cpu_bench bench/CpuRenderBench.cpp)
target_link_libraries(voxwall_cpu_bench PRIVATE voxwall::render voxwall::view)

# voxwall_channels_bench: render time per channel count, CPU and GL (docs/BENCHMARKS.md).
add_executable(voxwall_channels_bench bench/ChannelsRenderBench.cpp)
target_link_libraries(voxwall_channels_bench PRIVATE voxwall::render voxwall::view)
