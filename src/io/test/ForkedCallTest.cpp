// ForkedCallTest.cpp — work in a forked child: results and errors come back, a child's death
// (abort, segfault) becomes a one-line FormatError naming the file it was on.
#include "../ForkedCall.h"

#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

const std::vector<fs::path> kItems = {"/data/a.dcm", "/data/b.dcm", "/data/c.dcm"};

TEST(ForkedCall, ResultsComeBackAsBytesOrIntoTheBuffer) {
    const auto r = runForked(kItems, "/data", "lib", [](ForkedChannel&) {
        return std::vector<std::byte>{std::byte(1), std::byte(2), std::byte(3)};
    });
    EXPECT_EQ(r, (std::vector<std::byte>{std::byte(1), std::byte(2), std::byte(3)}));
    std::vector<std::byte> into(5 << 20);  // larger than a pipe's buffer
    const auto none = runForked(
        kItems, "/data", "lib",
        [](ForkedChannel& ch) {
            ch.progress(2);
            std::vector<std::byte> v(5 << 20);
            for (size_t i = 0; i < v.size(); ++i) v[i] = std::byte(i * 7);
            return v;
        },
        into);
    EXPECT_TRUE(none.empty());
    EXPECT_EQ(into[12345], std::byte(12345 * 7));
}

TEST(ForkedCall, ErrorsKeepTheirClassAndMessage) {
    expectError<ValueError>(
        [] {
            runForked(kItems, "/data", "lib", [](ForkedChannel&) -> std::vector<std::byte> {
                throw ValueError("/data/b.dcm: --channel 7 out of range");
            });
        },
        "/data/b.dcm", "--channel 7");
    expectError<IoError>(
        [] {
            runForked(kItems, "/data", "lib", [](ForkedChannel&) -> std::vector<std::byte> {
                fail<IoError>("/data/c.dcm", "cannot open");
            });
        },
        "/data/c.dcm", "cannot open");
}

TEST(ForkedCall, AChildsDeathNamesTheFileItWasOn) {
    expectError<FormatError>(
        [] {
            runForked(kItems, "/data", "lib", [](ForkedChannel& ch) -> std::vector<std::byte> {
                ch.progress(1);
                std::fprintf(stderr, "lib.cpp:12: check failed\nAssertion `x' failed.\n");
                std::abort();
            });
        },
        "/data/b.dcm", "lib crashed reading it (signal 6 SIGABRT): Assertion `x' failed.");
    expectError<FormatError>(
        [] {
            runForked(kItems, "/data", "lib", [](ForkedChannel& ch) -> std::vector<std::byte> {
                ch.progress(0);
                std::raise(SIGSEGV);
                return {};
            });
        },
        "/data/a.dcm", "lib");  // (under ASan its handler reports and exits instead)
    // No item yet: the whole input, or what `blame` finds.
    expectError<FormatError>(
        [] {
            runForked(kItems, "/data", "lib",
                      [](ForkedChannel&) -> std::vector<std::byte> { std::abort(); });
        },
        "/data", "SIGABRT");
    expectError<FormatError>(
        [] {
            runForked(
                kItems, "/data", "lib",
                [](ForkedChannel&) -> std::vector<std::byte> { std::abort(); }, {},
                [] { return std::optional<fs::path>("/data/c.dcm"); });
        },
        "/data/c.dcm", "SIGABRT");
    // A child that exits without a result is an error too.
    expectError<FormatError>(
        [] {
            runForked(kItems, "/data", "lib",
                      [](ForkedChannel&) -> std::vector<std::byte> { std::_Exit(0); });
        },
        "/data", "without a result");
}

// A hang inside the library (here a child that never returns: the stand-in for a GDCM loop on a
// crafted file) ends with one line once the child has been silent for VOXWALL_<LIB>_TIMEOUT s.
TEST(ForkedCall, AHungChildIsKilledAfterTheTimeout) {
    ::setenv("VOXWALL_LIB_TIMEOUT", "0.2", 1);
    expectError<FormatError>(
        [] {
            runForked(kItems, "/data", "lib", [](ForkedChannel& ch) -> std::vector<std::byte> {
                ch.progress(2);
                for (;;) ::pause();
            });
        },
        "/data/c.dcm", "lib was stopped after 0.2 s without progress");
    // A child that answers in time is not touched by the limit (a generous one: no timed test).
    ::setenv("VOXWALL_LIB_TIMEOUT", "60", 1);
    const auto r = runForked(kItems, "/data", "lib", [](ForkedChannel& ch) {
        for (uint32_t i = 0; i < 3; ++i) ch.progress(i);
        return std::vector<std::byte>{std::byte(9)};
    });
    EXPECT_EQ(r, std::vector<std::byte>{std::byte(9)});
    ::setenv("VOXWALL_LIB_TIMEOUT", "soon", 1);
    expectError<ValueError>([] { forkedTimeoutSeconds("lib"); }, "VOXWALL_LIB_TIMEOUT", "soon");
    ::unsetenv("VOXWALL_LIB_TIMEOUT");
    EXPECT_EQ(forkedTimeoutSeconds("lib"), kForkedTimeoutDefault);
}

}  // namespace
}  // namespace voxwall::io::test
