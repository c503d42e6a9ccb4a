// voxwall/node/RefinementClock.h — the front-end's counter of the detail level (paper 5.2).
//
// While the user interacts the target is the fallback texture's level. Once the view is still,
// the target steps one level finer each time both (a) refineMs have passed since the last step
// (or since the view came to rest) and (b) every render node reports its tiles loaded for the
// next level — so all tiles switch in the same frame and no tile ever waits on a load with the
// wall half switched. It stops at the finest level any tile needs (tiles clamp at their own
// budget level). Time is passed in, so the clock is tested without sleeping.
#pragma once

namespace voxwall::node {

class RefinementClock {
  public:
    /// fallbackLevel: the level of the resident fallback texture (the coarsest shown).
    RefinementClock(int fallbackLevel, double refineMs);

    /// The view moved (or the job starts): back to the fallback level.
    void interact(double nowMs);
    /// Target for the next frame. allReadyForNext: every node has loaded level target()-1 for
    /// its tiles; finestLevel: the finest level any tile can use (its budget level).
    void update(double nowMs, bool allReadyForNext, int finestLevel);

    int target() const { return mTarget; }
    int fallbackLevel() const { return mFallbackLevel; }
    /// The target has reached finestLevel (as of the last update).
    bool refined() const { return mRefined; }
    /// When the last step happened (or interaction stopped), ms.
    double lastStepMs() const { return mLastStepMs; }

  private:
    int mFallbackLevel;
    double mRefineMs;
    int mTarget;
    double mLastStepMs = 0;
    bool mRefined = false;
};

}  // namespace voxwall::node
