// voxwall/viewer/EventLog.h — the viewer's machine-readable log (--log FILE): one JSON object
// per line, each with "event" and "t" (ms since the viewer started), flushed as written so that
// a killed run still leaves what happened. Tests and benchmarks parse it instead of scraping
// the human log.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace voxwall::viewer {

class EventLog {
  public:
    EventLog() : mStart(std::chrono::steady_clock::now()) {}
    /// IoError naming the file if it cannot be created; an empty path logs nothing.
    void open(const std::filesystem::path& path);
    double nowMs() const;
    void write(const std::string& event, nlohmann::json fields = nlohmann::json::object());

  private:
    std::chrono::steady_clock::time_point mStart;
    std::ofstream mOut;
};

}  // namespace voxwall::viewer
