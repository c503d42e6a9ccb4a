// voxwall/core/ThreadPool.h — a fixed pool of worker threads.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace voxwall {

class ThreadPool {
  public:
    /// threads == 0 means one per hardware core. Threads that cannot be started (a memory or
    /// process limit) are left out with a warning; the pool then works with fewer, or with the
    /// calling thread alone.
    explicit ThreadPool(unsigned threads = 0);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    /// Threads that do the work: the workers, or 1 (the caller) when none could be started.
    unsigned size() const { return mWorkers.empty() ? 1u : static_cast<unsigned>(mWorkers.size()); }

    /// Runs fn on a worker; the future carries its result or exception.
    template <class F>
    auto submit(F&& fn) -> std::future<decltype(fn())> {
        using R = decltype(fn());
        auto task = std::make_shared<std::packaged_task<R()>>(std::forward<F>(fn));
        auto fut = task->get_future();
        enqueue([task] { (*task)(); });
        return fut;
    }

    /// Calls fn(i) for i in [0, n) across the pool and waits; rethrows the first exception.
    void parallelFor(size_t n, const std::function<void(size_t)>& fn);

    static unsigned hardwareThreads();
    /// One pool per process, one thread per core, for work that runs often (loading tiles):
    /// creating threads per call would cost more than small loads.
    static ThreadPool& shared();

  private:
    void enqueue(std::function<void()> job);
    void run();

    std::vector<std::thread> mWorkers;
    std::deque<std::function<void()>> mJobs;
    std::mutex mMutex;
    std::condition_variable mCv;
    bool mStop = false;
};

}  // namespace voxwall
