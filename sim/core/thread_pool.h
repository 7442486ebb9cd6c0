// The CPU backend's worker pool: a fixed set of threads that run index ranges of one parallel
// loop at a time. Results never depend on the thread count: every index is computed by the same
// code in the same order of its own inner loops, and reductions use fixed chunks (parallel.h).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace orilla {

class ThreadPool {
public:
    using RangeFn = void (*)(void* ctx, int64_t begin, int64_t end);

    explicit ThreadPool(int threads);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int threads() const { return static_cast<int>(m_workers.size()) + 1; }
    // Runs fn(ctx, b, e) over [0, n) in chunks of `grain`; the calling thread takes part.
    void run(int64_t n, int64_t grain, RangeFn fn, void* ctx);
    // The same with a callable: f(i) for every i in [0, n), in chunks of `grain`.
    template <class F>
    void forEach(int64_t n, int64_t grain, F& f) {
        run(
            n, grain,
            [](void* ctx, int64_t b, int64_t e) {
                F& fn = *static_cast<F*>(ctx);
                for (int64_t i = b; i < e; ++i) fn(i);
            },
            &f);
    }

    static ThreadPool& global();

private:
    void workerLoop();
    void drain();

    std::vector<std::thread> m_workers;
    std::mutex m_mutex;
    std::condition_variable m_wake, m_done;
    uint64_t m_generation = 0;
    bool m_stop = false;
    // The job being run.
    RangeFn m_fn = nullptr;
    void* m_ctx = nullptr;
    int64_t m_n = 0, m_grain = 1;
    std::atomic<int64_t> m_next{0};
    int m_active = 0;
};

}  // namespace orilla
