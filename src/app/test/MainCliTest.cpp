// MainCliTest.cpp — what every command shares: a crash (in practice the OpenGL driver under a
// memory limit) still ends with one line saying so, and keeps its signal exit status.
#include <gtest/gtest.h>

#include <string>

#include "CliTestUtil.h"

using namespace voxwall::test;

TEST(MainCli, ACrashSaysSoInOneLineAndKeepsItsSignal) {
    const auto r = runShellCommand("ulimit -c 0; VOXWALL_DEBUG_CRASH=1 " +
                                   std::string(VOXWALL_EXE) + " info /nonexistent 2>&1");
    EXPECT_EQ(r.exitCode, 128 + 11) << r.out;
    EXPECT_NE(r.out.find("voxwall: error: the process crashed with a segmentation fault"),
              std::string::npos)
        << r.out;
    // Under a memory limit the line says so.
    const auto limited = runShellCommand("ulimit -c 0; ulimit -v 4000000; VOXWALL_DEBUG_CRASH=1 " +
                                         std::string(VOXWALL_EXE) + " info /nonexistent 2>&1");
    EXPECT_NE(limited.out.find("limited to 3906 MiB"), std::string::npos) << limited.out;
}
