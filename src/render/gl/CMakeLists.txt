# render_gl: the GL backend, the only code that issues OpenGL 4.5 core calls for drawing volumes
# (libepoxy; a headless EGL context, or a window's context from display). Shaders are C++ raw
# strings in Shaders.h, so the library is self-contained. Its tests compare it with the CPU
# backend (white-box: they link render_cpu too).
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
voxwall_module(NAME render_gl DEPENDS core render
  LIBS PkgConfig::EPOXY
  TEST_LIBS voxwall::render_cpu voxwall::view)
