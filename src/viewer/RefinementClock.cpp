// RefinementClock.cpp — the level counter and its timer.
#include "voxwall/viewer/RefinementClock.h"

namespace voxwall::viewer {

void RefinementClock::start(int startLevel, int finest, double nowMs) {
    mActive = true;
    mStart = startLevel;
    mFinest = finest < startLevel ? finest : startLevel;
    mShown = -1;
    mLastMs = nowMs;
}

void RefinementClock::stop() {
    mActive = false;
    mShown = -1;
}

int RefinementClock::nextLevel() const {
    if (!mActive || done()) return -1;
    return mShown < 0 ? mStart : mShown - 1;
}

bool RefinementClock::due(double nowMs) const {
    if (nextLevel() < 0) return false;
    return mShown < 0 || nowMs - mLastMs >= mRefineMs;
}

void RefinementClock::switched(double nowMs) {
    if (nextLevel() < 0) return;
    mShown = nextLevel();
    mLastMs = nowMs;
}

}  // namespace voxwall::viewer
