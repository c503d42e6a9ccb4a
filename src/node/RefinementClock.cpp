// RefinementClock.cpp — the level counter of paper 5.2, gated by the nodes' load reports.
#include "voxwall/node/RefinementClock.h"

#include <algorithm>

namespace voxwall::node {

RefinementClock::RefinementClock(int fallbackLevel, double refineMs)
    : mFallbackLevel(fallbackLevel), mRefineMs(refineMs), mTarget(fallbackLevel) {}

void RefinementClock::interact(double nowMs) {
    mTarget = mFallbackLevel;
    mLastStepMs = nowMs;
    mRefined = false;
}

void RefinementClock::update(double nowMs, bool allReadyForNext, int finestLevel) {
    // Tiles never go finer than level 0, nor coarser than the fallback: clamp what the nodes say.
    const int finest = std::clamp(finestLevel, 0, mFallbackLevel);
    if (mTarget <= finest) {
        mRefined = true;
        return;
    }
    if (allReadyForNext && nowMs - mLastStepMs >= mRefineMs) {
        // One level per step, as the paper's counter: the nodes report readiness for the next
        // level only, and each step is a visible refinement on some tile.
        --mTarget;
        mLastStepMs = nowMs;
    }
    mRefined = mTarget <= finest;
}

}  // namespace voxwall::node
