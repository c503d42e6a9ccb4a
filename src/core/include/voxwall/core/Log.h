// voxwall/core/Log.h — logging setup (spdlog, to stderr).
#pragma once

#include <spdlog/spdlog.h>

namespace voxwall {

/// verbosity: 0 = warnings and errors, 1 = info (default), 2 = debug.
void initLogging(int verbosity);

}  // namespace voxwall
