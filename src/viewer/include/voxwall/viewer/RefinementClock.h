// voxwall/viewer/RefinementClock.h — the paper's refinement counter (section 5.2).
//
// After an interaction ends the wall steps through target levels start, start-1, ..., finest:
// every tile shows max(target, its own budget level), so all tiles switch in the same frame and
// each stops at its budget level. The first level is due at once; each later one refineMs after
// the previous switch, but never before its data is ready (the caller switches only when it has
// it), so a slow disk stretches the steps instead of tearing the wall. Times in milliseconds.
#pragma once

namespace voxwall::viewer {

class RefinementClock {
  public:
    explicit RefinementClock(double refineMs) : mRefineMs(refineMs) {}

    /// The level the first step shows after a fallback of level fallbackLevel: one finer than
    /// the fallback, but not finer than `finest`.
    static int startLevel(int fallbackLevel, int finest) {
        return fallbackLevel - 1 > finest ? fallbackLevel - 1 : finest;
    }
    /// A tile's level at target `target`.
    static int tileLevel(int target, int tileBudgetLevel) {
        return target > tileBudgetLevel ? target : tileBudgetLevel;
    }

    void start(int startLevel, int finest, double nowMs);
    /// Interaction: back to the fallback.
    void stop();

    bool active() const { return mActive; }
    /// Showing the fallback (no level switched to since the last start/stop).
    bool showingFallback() const { return mShown < 0; }
    int shownLevel() const { return mShown; }
    /// The level to switch to next; -1 when done or inactive.
    int nextLevel() const;
    bool done() const { return mActive && mShown >= 0 && mShown == mFinest; }
    /// True when the next level may be switched to now.
    bool due(double nowMs) const;
    /// The caller switched to nextLevel() at nowMs.
    void switched(double nowMs);
    double refineMs() const { return mRefineMs; }

  private:
    double mRefineMs;
    bool mActive = false;
    int mStart = 0, mFinest = 0, mShown = -1;
    double mLastMs = 0;
};

}  // namespace voxwall::viewer
