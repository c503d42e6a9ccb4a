# voxwall_module(NAME <name> [DEPENDS <modules...>] [LIBS <targets...>] [TEST_LIBS <targets...>])
#
# Every module looks alike: sources in src/<name>/*.cpp, public headers in
# src/<name>/include/voxwall/<name>/, unit tests in src/<name>/test/*Test.cpp, built into one
# test binary <name>_tests registered with ctest (label "unit"; select a module with -R).
function(voxwall_module)
  cmake_parse_arguments(M "" "NAME" "DEPENDS;LIBS;TEST_LIBS" ${ARGN})
  set(dir ${CMAKE_CURRENT_SOURCE_DIR})
  file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(srcs)
    add_library(voxwall_${M_NAME} STATIC ${srcs})
    set(scope PUBLIC)
    target_include_directories(voxwall_${M_NAME} PRIVATE ${dir})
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
    target_link_libraries(${M_NAME}_tests PRIVATE voxwall::${M_NAME} ${M_TEST_LIBS} GTest::gtest GTest::gtest_main)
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
