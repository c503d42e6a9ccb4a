#include "voxwall/store/BrickCache.h"

namespace voxwall::store {

BrickCache::Samples BrickCache::find(const std::string& brick, int level) {
    std::lock_guard lock(mMutex);
    auto it = mIndex.find(key(brick, level));
    if (it == mIndex.end()) {
        ++mStats.misses;
        return nullptr;
    }
    ++mStats.hits;
    mLru.splice(mLru.begin(), mLru, it->second);
    return it->second->samples;
}

bool BrickCache::contains(const std::string& brick, int level) const {
    std::lock_guard lock(mMutex);
    return mIndex.count(key(brick, level)) != 0;
}

void BrickCache::insert(const std::string& brick, int level, Samples samples) {
    if (!samples) return;
    const uint64_t size = samples->size();
    std::lock_guard lock(mMutex);
    const Key k = key(brick, level);
    if (auto it = mIndex.find(k); it != mIndex.end()) {
        mStats.bytesCached -= it->second->samples->size();
        mLru.erase(it->second);
        mIndex.erase(it);
    }
    if (size > mLimit) return;
    mLru.push_front({k, std::move(samples)});
    mIndex[k] = mLru.begin();
    mStats.bytesCached += size;
    while (mStats.bytesCached > mLimit && !mLru.empty()) {
        auto& last = mLru.back();
        mStats.bytesCached -= last.samples->size();
        mIndex.erase(last.key);
        mLru.pop_back();
        ++mStats.evictions;
    }
}

CacheStats BrickCache::stats() const {
    std::lock_guard lock(mMutex);
    return mStats;
}

void BrickCache::clear() {
    std::lock_guard lock(mMutex);
    mLru.clear();
    mIndex.clear();
    mStats.bytesCached = 0;
}

}  // namespace voxwall::store
