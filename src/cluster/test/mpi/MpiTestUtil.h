// MpiTestUtil.h — launching the built voxwall under mpirun in the multi-rank tests.
#pragma once

#include <string>

#include "voxwall/test/Shell.h"

namespace voxwall::test {

using Run = ShellResult;

/// stdout and stderr together.
inline Run shell(const std::string& cmd) {
    return runShellCommand(cmd + " 2>&1");
}

inline const std::string kExe = VOXWALL_EXE;

/// --mca ...single_copy_mechanism none: containers (CI) often forbid the cross-memory attach that
/// Open MPI's shared-memory transport uses for large messages such as tile images. env: more
/// mpirun options (-x VAR=value).
inline std::string mpirun(int np, const std::string& env = "") {
    return std::string(VOXWALL_MPIRUN) +
           " --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none -x "
           "LP_NUM_THREADS=1 " +
           env + " -np " + std::to_string(np) + " ";
}

}  // namespace voxwall::test
