// voxwall/core/Progress.h — progress reporting for long work.
//
// On a terminal, a bar redrawn in place on stderr; otherwise a plain line every 10%.
// Thread-safe: workers call advance().
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace voxwall {

class Progress {
  public:
    /// total in arbitrary units (bytes, bricks). quiet: report nothing.
    Progress(std::string label, uint64_t total, bool quiet = false);
    ~Progress();

    void advance(uint64_t units);
    /// Prints the final line (once).
    void finish();

  private:
    void draw(bool final);

    std::string mLabel;
    uint64_t mTotal;
    uint64_t mDone = 0;
    bool mQuiet;
    bool mTty;
    bool mFinished = false;
    int mLastDecile = -1;
    int mLastWidth = -1;
    std::chrono::steady_clock::time_point mStart;
    std::chrono::steady_clock::time_point mLastDraw;
    std::mutex mMutex;
};

}  // namespace voxwall
