// EventLog.cpp — JSON lines with a timestamp.
#include "voxwall/viewer/EventLog.h"

#include <cmath>

#include <fmt/format.h>

#include "voxwall/core/Error.h"

namespace voxwall::viewer {

void EventLog::open(const std::filesystem::path& path) {
    if (path.empty()) return;
    mOut.open(path, std::ios::trunc);
    if (!mOut) throw IoError(fmt::format("{}: cannot create the event log", path.string()));
}

double EventLog::nowMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - mStart)
        .count();
}

void EventLog::write(const std::string& event, nlohmann::json fields) {
    if (!mOut.is_open()) return;
    fields["event"] = event;
    fields["t"] = std::round(nowMs() * 10) / 10;
    mOut << fields.dump() << '\n';
    mOut.flush();
}

}  // namespace voxwall::viewer
