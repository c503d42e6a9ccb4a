find_package(glm CONFIG REQUIRED)
voxwall_module(NAME view DEPENDS core wall store LIBS glm::glm nlohmann_json::nlohmann_json)
