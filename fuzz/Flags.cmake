# fuzz/Flags.cmake — included by the root CMakeLists.txt when VOXWALL_FUZZ is ON (docs/FUZZING.md).
#
# Every module is compiled with libFuzzer's coverage instrumentation plus AddressSanitizer and
# UndefinedBehaviorSanitizer, so that the targets in fuzz/ see (and are guided by) the code they
# call. Only clang has libFuzzer; then fuzz/ is added.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VOXWALL_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang); see docs/FUZZING.md")
endif()
if(VOXWALL_SANITIZE)
  message(FATAL_ERROR "VOXWALL_FUZZ already builds with ASan + UBSan: leave VOXWALL_SANITIZE OFF")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -gline-tables-only)
add_link_options(-fsanitize=address,undefined)
# No target draws a picture: the CPU ray caster is linked only because node is. Its SIMD loops
# for every Highway target under these sanitizers took 38 min of one core to compile (the colour
# loop alone); the static target is enough to link and to keep the code in view.
add_compile_definitions(HWY_COMPILE_ONLY_STATIC=1)
# The targets name the voxwall::* libraries before they are defined: CMake resolves them later.
add_subdirectory(${CMAKE_CURRENT_LIST_DIR} ${CMAKE_BINARY_DIR}/fuzz)
