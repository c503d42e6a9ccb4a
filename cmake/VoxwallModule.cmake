# voxwall_module(NAME <name>
#                [DEPENDS <modules...>]          voxwall modules its public headers include
#                [PRIVATE_DEPENDS <modules...>]  voxwall modules only its sources use
#                [LIBS <targets...>]             libraries its public headers include
#                [PRIVATE_LIBS <targets...>]     libraries only its sources use
#                [TEST_LIBS <targets...>])
#
# Every module looks alike: sources in src/<name>/*.cpp, public headers in
# src/<name>/include/voxwall/<name>/, unit tests in src/<name>/test/*Test.cpp, built into one
# test binary <name>_tests registered with ctest (label "unit"; select a module with -R).
# PUBLIC dependencies reach whoever links the module; PRIVATE ones (GDCM and libtiff in io, MPI
# in cluster, epoxy in render_gl) do not: their include paths stay inside the module (a static
# library still brings them to the link). The test binary is white-box: it gets both.
#
# The modules each module may use (docs/ARCHITECTURE.md draws the graph), written once.
# A module that names any other fails at configure time.
set(VOXWALL_ALLOWED_core "")
set(VOXWALL_ALLOWED_io core)
set(VOXWALL_ALLOWED_wavelet core)
set(VOXWALL_ALLOWED_store core io wavelet)
set(VOXWALL_ALLOWED_wall core)
set(VOXWALL_ALLOWED_view core wall store)
# render: "never store": it draws render::LevelData; node reads the store (and plans with view)
# for it. Its two backends are siblings (neither uses the other); display shows pictures in
# windows, with the GL backend's drawing code.
set(VOXWALL_ALLOWED_render core wall)
set(VOXWALL_ALLOWED_render_gl core wall render)
set(VOXWALL_ALLOWED_render_cpu core wall render)
set(VOXWALL_ALLOWED_display core wall render render_gl)
# node picks a backend (TileBackends.h): the only module below app that names both.
set(VOXWALL_ALLOWED_node core wall store view render render_gl render_cpu display)
set(VOXWALL_ALLOWED_cluster core wall store view render display node)
# remote: the web remote's server (a thread of its own); the viewer drains its inbox each frame.
set(VOXWALL_ALLOWED_remote core wall view render node)
set(VOXWALL_ALLOWED_viewer core wall store view render display node remote)
# python: the `voxwall` Python module (store reads, convert, plan, render through node's engine).
set(VOXWALL_ALLOWED_python core io wall store view render display node)

function(voxwall_check_module_deps name)
  if(NOT DEFINED VOXWALL_ALLOWED_${name})
    message(FATAL_ERROR "voxwall_module(${name}): not in the table of allowed dependencies "
                        "(cmake/VoxwallModule.cmake)")
  endif()
  foreach(dep ${ARGN})
    if(NOT dep IN_LIST VOXWALL_ALLOWED_${name})
      message(FATAL_ERROR "voxwall_module(${name}): may not depend on ${dep} "
                          "(allowed: ${VOXWALL_ALLOWED_${name}}; cmake/VoxwallModule.cmake)")
    endif()
  endforeach()
endfunction()

function(voxwall_module)
  cmake_parse_arguments(M "" "NAME" "DEPENDS;PRIVATE_DEPENDS;LIBS;PRIVATE_LIBS;TEST_LIBS" ${ARGN})
  voxwall_check_module_deps(${M_NAME} ${M_DEPENDS} ${M_PRIVATE_DEPENDS})
  set(dir ${CMAKE_CURRENT_SOURCE_DIR})
  file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  set(private_deps "")
  foreach(dep ${M_PRIVATE_DEPENDS})
    list(APPEND private_deps voxwall::${dep})
  endforeach()
  if(srcs)
    add_library(voxwall_${M_NAME} STATIC ${srcs})
    if(VOXWALL_BUILD_PYTHON)
      # linked into the Python extension (a shared object) as well as into the executables
      set_target_properties(voxwall_${M_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    endif()
    set(scope PUBLIC)
    target_include_directories(voxwall_${M_NAME} PRIVATE ${dir})
    target_link_libraries(voxwall_${M_NAME} PRIVATE ${private_deps} ${M_PRIVATE_LIBS})
  else()
    # A module still being written (headers only) must not break everyone's build.
    add_library(voxwall_${M_NAME} INTERFACE)
    set(scope INTERFACE)
  endif()
  add_library(voxwall::${M_NAME} ALIAS voxwall_${M_NAME})
  target_include_directories(voxwall_${M_NAME} ${scope} ${dir}/include)
  foreach(dep ${M_DEPENDS})
    target_link_libraries(voxwall_${M_NAME} ${scope} voxwall::${dep})
  endforeach()
  target_link_libraries(voxwall_${M_NAME} ${scope} ${M_LIBS})

  file(GLOB tests CONFIGURE_DEPENDS ${dir}/test/*.cpp)
  if(tests)
    add_executable(${M_NAME}_tests ${tests})
    set_target_properties(${M_NAME}_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    target_link_libraries(${M_NAME}_tests PRIVATE voxwall::${M_NAME} ${private_deps}
      ${M_PRIVATE_LIBS} ${M_TEST_LIBS} GTest::gtest GTest::gtest_main)
    target_include_directories(${M_NAME}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
    target_compile_definitions(${M_NAME}_tests PRIVATE
      VOXWALL_MRI_HEAD="${VOXWALL_MRI_HEAD}"
      VOXWALL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      VOXWALL_BINARY_DIR="${CMAKE_BINARY_DIR}")
    include(GoogleTest)
    gtest_discover_tests(${M_NAME}_tests
      PROPERTIES LABELS unit
      DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# voxwall_xvfb_tests(<test names...>)
#
# Tests that start an Xvfb of their own (tests/support/voxwall/test/XvfbServer.h) share one
# RESOURCE_LOCK, so ctest -j never runs two of them at once: with two side by side, GLFW was seen
# to fail "Failed to open display" on a server that had just answered an X11 connection setup (1 in
# 4 runs of these 7 tests at -j2, never in 6 serial runs; rarely even serialised, which was the
# server resetting after its last client left: XvfbServer now starts it with -noreset). Call it in
# the directory that discovers the tests, after gtest_discover_tests: ctest reads the include files
# in the order they were added.
function(voxwall_xvfb_tests)
  set(file ${CMAKE_CURRENT_BINARY_DIR}/xvfb_tests.cmake)
  file(WRITE ${file} "set_tests_properties(${ARGN} PROPERTIES RESOURCE_LOCK xvfb)\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
endfunction()
