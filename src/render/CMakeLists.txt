# render: what every backend shares, with no GL and no SIMD in it: the sampling plan, transfer
# functions, channel settings, images, empty-space ranges and the TileBackend interface. Level
# volumes come in as render::LevelData (TileBackend.h): render never includes a store header.
# The backends are modules of their own below it: render/gl (OpenGL) and render/cpu (the SIMD
# ray caster), siblings that never include each other.
find_package(glm CONFIG REQUIRED)
find_package(PNG REQUIRED)
voxwall_module(NAME render DEPENDS core wall
  LIBS glm::glm nlohmann_json::nlohmann_json
  PRIVATE_LIBS PNG::PNG)

add_subdirectory(gl)
add_subdirectory(cpu)
