// Stopwatch.h (private) — milliseconds since a start point, for the per-tile timings.
#pragma once

#include <chrono>

namespace voxwall::render {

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

}  // namespace voxwall::render
