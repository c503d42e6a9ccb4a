cmake_minimum_required(VERSION 3.25)
project(voxwall VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# The executable lands in build/ (the README's commands rely on it).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

option(VOXWALL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(VOXWALL_TSAN "Build with ThreadSanitizer (not with VOXWALL_SANITIZE; docs/RENDERING.md)" OFF)
option(VOXWALL_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(VOXWALL_WERROR)
  add_compile_options(-Werror)
endif()
if(VOXWALL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VOXWALL_TSAN)
  if(VOXWALL_SANITIZE)
    message(FATAL_ERROR "VOXWALL_TSAN and VOXWALL_SANITIZE cannot be combined")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
option(VOXWALL_FUZZ "Build the libFuzzer targets in fuzz/ (clang; docs/FUZZING.md)" OFF)
if(VOXWALL_FUZZ)
  include(fuzz/Flags.cmake)  # instruments every module, adds fuzz/
endif()
# The Python module (src/python): pybind11 over the same static libraries, so the modules'
# libraries are built as position-independent code (voxwall_module; the executables and tests
# are compiled as before). Sanitizer and fuzz builds leave the module out: an instrumented
# extension cannot load into an uninstrumented interpreter.
option(VOXWALL_PYTHON "Build the voxwall Python module (pybind11, docs/PYTHON.md)" ON)
if(VOXWALL_PYTHON AND NOT VOXWALL_SANITIZE AND NOT VOXWALL_TSAN AND NOT VOXWALL_FUZZ)
  set(VOXWALL_BUILD_PYTHON ON)
endif()

enable_testing()
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

include(cmake/VoxwallModule.cmake)

# Test data shipped by Debian's mricron-data package (real MRI head).
set(VOXWALL_MRI_HEAD "/usr/share/mricron/templates/ch2.nii.gz" CACHE FILEPATH "Real MRI volume for tests")

foreach(module core io wavelet store wall view render display node cluster remote viewer)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()
add_subdirectory(src/app)
if(VOXWALL_BUILD_PYTHON)
  add_subdirectory(src/python)
endif()
