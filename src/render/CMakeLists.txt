# render: the only module that touches OpenGL (4.5 core through libepoxy; EGL headless, GLFW
# windows). Shaders are C++ raw strings in Shaders.h, so the library is self-contained.
find_package(glm CONFIG REQUIRED)
find_package(PNG REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
# Level volumes come in as render::LevelData (TileBackend.h): render never includes a store
# header. Its tests (white-box) build views, stores and walls: view (and through it store, io).
voxwall_module(NAME render DEPENDS core wall
  LIBS glm::glm nlohmann_json::nlohmann_json
  PRIVATE_LIBS PkgConfig::EPOXY PkgConfig::GLFW PNG::PNG
  TEST_LIBS voxwall::view)
voxwall_xvfb_tests(GlfwWindow.RendersIntoAWindow GlfwWindow.AMissingMonitorIsAClearError)
