voxwall_module(NAME core LIBS fmt::fmt spdlog::spdlog Threads::Threads nlohmann_json::nlohmann_json)
