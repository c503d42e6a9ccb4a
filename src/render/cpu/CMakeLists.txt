# render_cpu: the CPU backend: the ray caster (Google Highway's SIMD loop, one build per x86
# target, picked at run time; threaded over screen blocks) and its empty-space cell map.
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
voxwall_module(NAME render_cpu DEPENDS core render
  PRIVATE_LIBS PkgConfig::HWY
  TEST_LIBS voxwall::render_gl voxwall::view)

# voxwall_cpu_bench: the CPU ray caster timed on one tile (bench/render.sh, bench/view.sh).
add_executable(voxwall_cpu_bench bench/CpuRenderBench.cpp)
target_link_libraries(voxwall_cpu_bench PRIVATE voxwall::render_cpu voxwall::view)
