voxwall_module(NAME store DEPENDS core io PRIVATE_DEPENDS wavelet LIBS nlohmann_json::nlohmann_json)
