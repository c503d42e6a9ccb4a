// voxwall/store/StoreSummary.h — what a store holds, as `voxwall info --json` prints it (and the
// Python module's Store.info() returns).
#pragma once

#include <nlohmann/json.hpp>

#include "voxwall/store/Manifest.h"

namespace voxwall::store {

/// dims, sample type, channels, interpretation, spacing, octree, bytes raw / stored / per level,
/// level dims, background, threshold, the error bound, the value mapping and the source.
nlohmann::json summaryJson(const Manifest& m);

}  // namespace voxwall::store
