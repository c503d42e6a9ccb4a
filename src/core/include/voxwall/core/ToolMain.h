// voxwall/core/ToolMain.h — the main() of voxwall's small tools (the benches): where the work
// throws, one line on stderr naming the tool and the error, and the tool's exit code.
#pragma once

#include <cstdio>
#include <exception>

namespace voxwall {

/// run(argc, argv); where it throws, "NAME: what" on stderr and `failure`.
template <class Run>
int toolMain(const char* name, int argc, char** argv, Run run, int failure = 1) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", name, e.what());
        return failure;
    }
}

}  // namespace voxwall
