voxwall_module(NAME wall DEPENDS core LIBS nlohmann_json::nlohmann_json)
