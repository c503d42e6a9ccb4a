// MpiTestUtil.h — launching the built voxwall under mpirun in the multi-rank tests.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "voxwall/test/Shell.h"
#include "voxwall/test/TestWalls.h"
#include "voxwall/test/XvfbServer.h"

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

/// A folder of this process for test `name`'s files: the temporary folder's voxwall-NAME-PID.
inline std::filesystem::path mpiTestDir(const std::string& name) {
    return std::filesystem::temp_directory_path() /
           ("voxwall-" + name + "-" + std::to_string(::getpid()));
}

/// A fresh `dir` with a two-channel store (a ZCYX hyperstack: channel 0 green on the left,
/// channel 1 magenta on the right, overlapping in the middle; 2 levels) and a 2x1 wall file
/// with one tile on each of two nodes; the store's path ("" if making it failed).
inline std::string twoChannelStore(const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "make.py") << R"(
import sys
import numpy as np
import tifffile
hs = np.zeros((32, 2, 32, 32), np.uint8)
hs[4:28, 0, 4:28, 2:20] = 180
hs[4:28, 1, 4:28, 12:30] = 180
tifffile.imwrite(sys.argv[1] + '/hs.tif', hs, imagej=True, metadata={'axes': 'ZCYX'})
)";
    if (std::system(
            ("/usr/bin/python3 " + (dir / "make.py").string() + " " + dir.string()).c_str()) != 0)
        return "";
    const std::string store = (dir / "two.store").string();
    if (shell(kExe + " convert " + (dir / "hs.tif").string() + " " + store +
              " --levels 2 --depth 1 --no-progress")
            .exitCode != 0)
        return "";
    std::ofstream(dir / "wall.json") << testWallJson(
        "test-2x1", 2, 1, 160, 160, {{"nodeA", {{0, 0, 0}}}, {"nodeB", {{1, 0, 0}}}},
        /*bezels=*/false);
    return store;
}

/// A test of `view` on the two-channel store and its wall (twoChannelStore), made in
/// mpiTestDir(name), on an Xvfb of its own; before and after: the paths of its screenshots before
/// and after the change the test makes.
class TwoChannelViewTest : public ::testing::Test {
  protected:
    explicit TwoChannelViewTest(const std::string& name) : dir(mpiTestDir(name)) {}
    void SetUp() override {
        ASSERT_FALSE(x.display().empty()) << "Xvfb did not start (is it installed?)";
        store = twoChannelStore(dir);
        ASSERT_FALSE(store.empty());
    }

    XvfbServer x;
    const std::filesystem::path dir;
    std::string store;
    const std::string before = (dir / "before.png").string(), after = (dir / "after.png").string();
};

}  // namespace voxwall::test
