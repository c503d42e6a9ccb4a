#include "voxwall/core/ThreadPool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

using voxwall::ThreadPool;

TEST(ThreadPool, ParallelForVisitsEveryIndexOnce) {
    ThreadPool pool(3);
    std::vector<std::atomic<int>> hits(1000);
    pool.parallelFor(hits.size(), [&](size_t i) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
}

TEST(ThreadPool, ParallelForRethrows) {
    ThreadPool pool(2);
    EXPECT_THROW(pool.parallelFor(100, [](size_t i) { if (i == 57) throw std::runtime_error("x"); }),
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
