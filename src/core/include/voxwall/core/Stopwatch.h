// voxwall/core/Stopwatch.h — milliseconds since a start point, for per-tile and per-frame
// timings.
#pragma once

#include <chrono>

namespace voxwall {

class Stopwatch {
  public:
    Stopwatch() : mStart(std::chrono::steady_clock::now()) {}
    double ms() const {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - mStart)
            .count();
    }

  private:
    std::chrono::steady_clock::time_point mStart;
};

}  // namespace voxwall
