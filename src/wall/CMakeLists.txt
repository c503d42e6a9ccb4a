voxwall_module(NAME wall DEPENDS core LIBS nlohmann_json::nlohmann_json)

# The built-in walls (Wall::preset) are the files walls/<name>.json, embedded at build time.
set(presets desktop hiperwall)
set(preset_files "")
foreach(name ${presets})
  list(APPEND preset_files ${PROJECT_SOURCE_DIR}/walls/${name}.json)
endforeach()
set(presets_inc ${CMAKE_CURRENT_BINARY_DIR}/generated/WallPresets.inc)
add_custom_command(
  OUTPUT ${presets_inc}
  COMMAND ${CMAKE_COMMAND} -DOUT=${presets_inc} -DDIR=${PROJECT_SOURCE_DIR}/walls
          "-DNAMES=${presets}" -P ${PROJECT_SOURCE_DIR}/cmake/EmbedWalls.cmake
  DEPENDS ${preset_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedWalls.cmake
  COMMENT "Embedding the wall presets (walls/*.json)"
  VERBATIM)
target_sources(voxwall_wall PRIVATE ${presets_inc})
target_include_directories(voxwall_wall PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
