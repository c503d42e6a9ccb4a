#include "voxwall/core/ThreadPool.h"

#include <atomic>

namespace voxwall {

unsigned ThreadPool::hardwareThreads() {
    unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : n;
}

ThreadPool::ThreadPool(unsigned threads) {
    if (threads == 0) threads = hardwareThreads();
    mWorkers.reserve(threads);
    for (unsigned i = 0; i < threads; ++i) mWorkers.emplace_back([this] { run(); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    mCv.notify_all();
    for (auto& t : mWorkers) t.join();
}

void ThreadPool::enqueue(std::function<void()> job) {
    {
        std::lock_guard lock(mMutex);
        mJobs.push_back(std::move(job));
    }
    mCv.notify_one();
}

void ThreadPool::run() {
    for (;;) {
        std::function<void()> job;
        {
            std::unique_lock lock(mMutex);
            mCv.wait(lock, [this] { return mStop || !mJobs.empty(); });
            if (mJobs.empty()) return;
            job = std::move(mJobs.front());
            mJobs.pop_front();
        }
        job();
    }
}

void ThreadPool::parallelFor(size_t n, const std::function<void(size_t)>& fn) {
    if (n == 0) return;
    // Work stealing by a shared counter keeps uneven items (empty vs full bricks) balanced.
    std::atomic<size_t> next{0};
    const size_t workers = std::min<size_t>(n, mWorkers.size());
    std::vector<std::future<void>> futures;
    futures.reserve(workers);
    for (size_t w = 0; w < workers; ++w) {
        futures.push_back(submit([&] {
            for (size_t i; (i = next.fetch_add(1)) < n;) fn(i);
        }));
    }
    std::exception_ptr first;
    for (auto& f : futures) {
        try {
            f.get();
        } catch (...) {
            if (!first) first = std::current_exception();
            next.store(n);
        }
    }
    if (first) std::rethrow_exception(first);
}

}  // namespace voxwall
