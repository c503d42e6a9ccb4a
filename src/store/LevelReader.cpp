// LevelReader.cpp — the coarser-level fallback of a read.
#include "voxwall/store/LevelReader.h"

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"

namespace voxwall::store {

Box3i levelBox(const Manifest& m, const Box3i& box0, int level) {
    return intersect(toLevel(intersect(box0, m.volumeBox()), level),
                     {{0, 0, 0}, m.levelDims(level)});
}

LevelReadResult readLevelOrCoarser(const VolumeStore& store, int level, const Box3i& box0,
                                   const LevelReadOptions& options) {
    const Manifest& m = store.manifest();
    const Stopwatch watch;
    LevelReadResult r;
    for (int k = level;; ++k) {
        const Vec3i d = levelBox(m, box0, k).size();
        if (k < m.maxLevel() &&
            (d.x > options.maxEdge || d.y > options.maxEdge || d.z > options.maxEdge)) {
            r.warnings.push_back(
                fmt::format("a {} box at level {} exceeds the renderer's limit {}; using level {}",
                            toString(d), k, options.maxEdge, k + 1));
            continue;
        }
        try {
            r.volume = store.readBox(k, box0, &r.stats, options.threads);
            r.ms = watch.ms();
            return r;
        } catch (const FormatError& e) {
            if (k >= m.maxLevel()) throw;
            r.warnings.push_back(
                fmt::format("level {} unreadable ({}); trying level {}", k, e.what(), k + 1));
        }
    }
}

}  // namespace voxwall::store
