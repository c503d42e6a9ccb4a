#include "voxwall/core/Progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace voxwall {

Progress::Progress(std::string label, uint64_t total, bool quiet)
    : mLabel(std::move(label)),
      mTotal(total == 0 ? 1 : total),
      mQuiet(quiet),
      mTty(isatty(STDERR_FILENO) != 0),
      mStart(std::chrono::steady_clock::now()),
      mLastDraw(mStart) {}

Progress::~Progress() {
    // An unfinished bar (an error unwound us) only ends its line, so the error prints cleanly.
    std::lock_guard lock(mMutex);
    if (!mQuiet && mTty && !mFinished && mLastWidth >= 0) std::fputs("\n", stderr);
}

void Progress::advance(uint64_t units) {
    std::lock_guard lock(mMutex);
    mDone = std::min(mTotal, mDone + units);
    draw(false);
}

void Progress::finish() {
    std::lock_guard lock(mMutex);
    if (mFinished) return;
    mDone = mTotal;
    draw(true);
    mFinished = true;
}

void Progress::draw(bool final) {
    if (mQuiet || mFinished) return;
    const auto now = std::chrono::steady_clock::now();
    const double frac = double(mDone) / double(mTotal);
    const double secs = std::chrono::duration<double>(now - mStart).count();
    if (mTty) {
        if (!final && now - mLastDraw < std::chrono::milliseconds(100) && mLastWidth >= 0) return;
        mLastDraw = now;
        constexpr int kWidth = 40;
        const int filled = int(frac * kWidth);
        std::string bar(size_t(filled), '#');
        bar.resize(kWidth, '.');
        fmt::print(stderr, "\r{} [{}] {:5.1f}% {:6.1f}s", mLabel, bar, frac * 100.0, secs);
        mLastWidth = kWidth;
        if (final) std::fputs("\n", stderr);
        std::fflush(stderr);
    } else {
        const int decile = int(frac * 10.0);
        if (decile == mLastDecile && !final) return;
        if (final && mLastDecile == 10) return;
        mLastDecile = decile;
        fmt::print(stderr, "{}: {:3.0f}% ({:.1f}s)\n", mLabel, frac * 100.0, secs);
    }
}

}  // namespace voxwall
