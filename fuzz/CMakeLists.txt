# fuzz/ — libFuzzer targets (VOXWALL_FUZZ=ON; docs/FUZZING.md). One executable per target,
# fuzz/<name>.cpp -> build-fuzz/fuzz/fuzz_<name>, its seeds in fuzz/corpus/<name>/ and the
# reproducers of what it found in fuzz/findings/<name>/.
function(voxwall_fuzz_target name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(fuzz_all fuzz_${name})
endfunction()

add_custom_target(fuzz_all)
voxwall_fuzz_target(brick voxwall::store)
voxwall_fuzz_target(manifest voxwall::store)
voxwall_fuzz_target(shard voxwall::store)
voxwall_fuzz_target(nifti voxwall::io)
voxwall_fuzz_target(nrrd voxwall::io)
voxwall_fuzz_target(tiff voxwall::io)
voxwall_fuzz_target(ome voxwall::io)
target_include_directories(fuzz_ome PRIVATE ${PROJECT_SOURCE_DIR}/src/io)  # TiffLayout.h
voxwall_fuzz_target(png voxwall::io)
voxwall_fuzz_target(dicom voxwall::io)
target_include_directories(fuzz_dicom PRIVATE ${PROJECT_SOURCE_DIR}/src/io)  # ForkedCall.h
voxwall_fuzz_target(raw voxwall::io)
voxwall_fuzz_target(zarr voxwall::io)
voxwall_fuzz_target(convert voxwall::store)
voxwall_fuzz_target(tf voxwall::render voxwall::io)
voxwall_fuzz_target(view voxwall::view)
voxwall_fuzz_target(camera_path voxwall::node)

# The seed writer of fuzz/make_corpus.sh (voxwall's own brick encoder and manifest writer).
add_executable(fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE voxwall::store)
target_include_directories(fuzz_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
