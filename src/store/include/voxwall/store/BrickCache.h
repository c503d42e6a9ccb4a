// voxwall/store/BrickCache.h — decoded bricks in RAM, least recently used out first.
//
// The paper's future work (section 10): memory caching so that a small rotation or pan reuses
// what is loaded. Entries are one brick at one level, as samples (uint8 or uint16, the brick's
// padded extent at that level, every channel: C interleaved samples per voxel), keyed by
// (octant path, level). The byte limit counts sample bytes (C per voxel); inserting beyond it
// evicts the least recently used entries. Thread-safe.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace voxwall::store {

struct CacheStats {
    uint64_t hits = 0, misses = 0, evictions = 0;
    uint64_t bytesCached = 0;  ///< current sample bytes held
};

class BrickCache {
  public:
    using Samples = std::shared_ptr<const std::vector<std::byte>>;

    explicit BrickCache(uint64_t byteLimit) : mLimit(byteLimit) {}

    /// The cached samples of (brick, level), or null (a miss). A hit becomes most recent.
    Samples find(const std::string& brick, int level);
    /// Inserts (or replaces) an entry, then evicts down to the limit. An entry larger than the
    /// whole limit is not kept.
    void insert(const std::string& brick, int level, Samples samples);
    bool contains(const std::string& brick, int level) const;

    CacheStats stats() const;
    uint64_t byteLimit() const { return mLimit; }
    void clear();

  private:
    using Key = std::string;  // "<path>@<level>"
    struct Entry {
        Key key;
        Samples samples;
    };
    static Key key(const std::string& brick, int level) {
        return brick + "@" + std::to_string(level);
    }

    uint64_t mLimit;
    mutable std::mutex mMutex;
    std::list<Entry> mLru;  // front = most recent
    std::unordered_map<Key, std::list<Entry>::iterator> mIndex;
    CacheStats mStats;
};

}  // namespace voxwall::store
