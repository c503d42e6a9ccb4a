#include "voxwall/core/ThreadPool.h"

#include <atomic>
#include <system_error>

#include <spdlog/spdlog.h>

namespace voxwall {

unsigned ThreadPool::hardwareThreads() {
    unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : n;
}

ThreadPool& ThreadPool::shared() {
    static ThreadPool pool(0);
    return pool;
}

ThreadPool::ThreadPool(unsigned threads) {
    if (threads == 0) threads = hardwareThreads();
    mWorkers.reserve(threads);
    for (unsigned i = 0; i < threads; ++i) {
        try {
            mWorkers.emplace_back([this] { run(); });
        } catch (const std::system_error& e) {
            // No thread to be had (a memory or process limit): work with the ones there are.
            // parallelFor's caller drains the items itself and submit runs jobs inline without
            // workers, so the pool stays correct, only slower.
            spdlog::warn("could start only {} of {} worker threads ({}); going on with fewer",
                         mWorkers.size(), threads, e.what());
            break;
        }
    }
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
    if (mWorkers.empty()) {
        job();  // no worker could be started
        return;
    }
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
    // Items are claimed from a shared counter (uneven items, such as empty and full bricks, stay
    // balanced) by the workers and by the calling thread itself. The caller waits for items, not
    // for workers: a call from inside a pool task, or on a busy pool, still completes, and helper
    // tasks that start after the work is gone return at once (they own the state with us).
    struct State {
        std::atomic<size_t> next{0};
        std::atomic<bool> failed{false};
        size_t n = 0, finished = 0;
        std::function<void(size_t)> fn;
        std::exception_ptr error;
        std::mutex mutex;
        std::condition_variable cv;
    };
    auto st = std::make_shared<State>();
    st->n = n;
    st->fn = fn;
    auto drain = [](const std::shared_ptr<State>& s) {
        size_t mine = 0;
        for (size_t i; (i = s->next.fetch_add(1)) < s->n; ++mine) {
            if (s->failed.load()) continue;  // after an error the rest is skipped, but counted
            try {
                s->fn(i);
            } catch (...) {
                std::lock_guard lock(s->mutex);
                if (!s->error) s->error = std::current_exception();
                s->failed.store(true);
            }
        }
        if (mine > 0) {
            std::lock_guard lock(s->mutex);
            s->finished += mine;
            s->cv.notify_all();
        }
    };
    const size_t helpers = std::min<size_t>(n - 1, mWorkers.size());
    for (size_t w = 0; w < helpers; ++w) enqueue([st, drain] { drain(st); });
    drain(st);
    std::unique_lock lock(st->mutex);
    st->cv.wait(lock, [&] { return st->finished == st->n; });
    if (st->error) std::rethrow_exception(st->error);
}

}  // namespace voxwall
