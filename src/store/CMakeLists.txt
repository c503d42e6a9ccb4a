voxwall_module(NAME store DEPENDS core io wavelet LIBS nlohmann_json::nlohmann_json)
