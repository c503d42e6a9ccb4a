#include "voxwall/core/ThreadPool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <stdexcept>
#include <string>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

using voxwall::ThreadPool;

TEST(ThreadPool, ParallelForVisitsEveryIndexOnce) {
    ThreadPool pool(3);
    std::vector<std::atomic<int>> hits(1000);
    pool.parallelFor(hits.size(), [&](size_t i) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
}

TEST(ThreadPool, ParallelForRethrows) {
    ThreadPool pool(2);
    EXPECT_THROW(pool.parallelFor(100,
                                  [](size_t i) {
                                      if (i == 57) throw std::runtime_error("x");
                                  }),
                 std::runtime_error);
}

TEST(ThreadPool, SubmitReturnsValue) {
    ThreadPool pool(1);
    EXPECT_EQ(pool.submit([] { return 42; }).get(), 42);
}

TEST(ThreadPool, NestedParallelForOnTheSamePoolCompletes) {
    // A parallelFor issued from inside a pool task must not wait for busy workers.
    ThreadPool pool(2);
    std::atomic<int> total{0};
    pool.parallelFor(4, [&](size_t) { pool.parallelFor(8, [&](size_t) { total++; }); });
    EXPECT_EQ(total.load(), 32);
}

// A pool asked for more threads than the address-space limit allows: it starts what it can
// (or none) and still does all the work, instead of std::terminate from a half-built vector of
// threads (what `ulimit -v` near the store's size would give).
TEST(ThreadPool, ThreadsThatCannotStartAreLeftOut) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: RLIMIT_AS cannot bite";
#endif
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        long vmKb = 0;
        std::ifstream status("/proc/self/status");
        for (std::string line; std::getline(status, line);)
            if (line.rfind("VmSize:", 0) == 0) vmKb = std::stol(line.substr(7));
        // Room for a few 8 MiB thread stacks at most.
        const rlim_t limit = rlim_t(vmKb + 20 * 1024) * 1024;
        const rlimit rl{limit, limit};
        if (vmKb == 0 || ::setrlimit(RLIMIT_AS, &rl) != 0) ::_exit(3);
        ThreadPool pool(64);
        if (pool.size() < 1 || pool.size() >= 64) ::_exit(4);  // the limit must bite
        std::atomic<long> sum{0};
        pool.parallelFor(1000, [&](size_t i) { sum += long(i); });
        if (sum != 999L * 1000 / 2) ::_exit(5);
        if (pool.submit([] { return 7; }).get() != 7) ::_exit(6);
        ::_exit(0);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << WTERMSIG(status);
    EXPECT_EQ(WEXITSTATUS(status), 0);
}
