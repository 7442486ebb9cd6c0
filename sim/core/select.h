// IndexSelection: the indices i in [0, n) for which a predicate holds, in a buffer of the
// backend, for passes that have work only for a few particles (the wall terms: a particle
// beyond the support of every wall skips its term, and over all particles such a kernel ran
// warps in which a few lanes walked the walls and the rest idled).
//
// The CPU fills it in index order (chunk counts, a prefix, then each chunk's indices: the same
// at any thread count). On CUDA each selected thread takes its slot with an atomic add, so the
// order varies from run to run: use it only for passes whose per-index results do not depend on
// the order in which the indices run (each writes its own particle and reads nothing another
// writes), which then stay bit for bit what a pass over every index gives.
//
// On CUDA the count stays on the device: the selection and the passes over it are queued without
// waiting for the host (a read-back of the count before the step's first pass cost the 100k step
// 0.1 ms on an H200). The passes' kernels loop over the device's count with as many threads as
// the last selection had indices (read back asynchronously), so any thread count is correct.
#pragma once

#include <algorithm>
#include <vector>

#include "sim/core/lanes.h"
#include "sim/core/memory.h"
#include "sim/core/parallel.h"
#include "sim/core/platform.h"

namespace orilla {

// What a pass captures: the selected indices, or all of [0, count) without an index.
struct IndexList {
    const int* index = nullptr;        // null: the identity over [0, count)
    int count = 0;                     // the CPU's count; on CUDA the n it was selected from
    const int* deviceCount = nullptr;  // CUDA: the count, on the device
    int threads = 0;                   // CUDA: threads for a pass over it (any number is correct)
};

#if defined(__CUDACC__)
template <class Pred>
__global__ void selectIndicesKernel(int n, Pred pred, int* out, int* count) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n && pred(i)) out[atomicAdd(count, 1)] = i;
}

// A group of `lanes` threads per index (lanes.h); every lane of a group takes the same k, so a
// group is always whole (its shuffles name only its own lanes). index null: the identity over n.
template <class F>
__global__ void forEachSelectedOnLanesKernel(const int* index, const int* count, int n, int lanes, F f) {
    const int c = index ? *count : n;
    const int t = blockIdx.x * blockDim.x + threadIdx.x;
    const Lanes group = lanesOfThread(threadIdx.x, lanes);
    const int stride = gridDim.x * blockDim.x / lanes;
    for (int k = t / lanes; k < c; k += stride) f(index ? index[k] : k, group);
}
#endif

// f(i, lanes) for every i of the list, its walks shared by `lanes` lanes (a power of two up to
// 32; lanes.h): on CUDA as many threads per index, on the CPU one thread with `lanes` slots per
// sum. The lanes of an index hold the same sums; only lanes.leader() writes.
template <class F>
void parallelForSelected(Backend backend, const char* name, const IndexList& list, int lanes, F f) {
    if (backend == Backend::Cuda) {
#if defined(__CUDACC__)
        if (list.count <= 0) return;
        // Any thread count is correct (the kernel's loop strides over the count): at most 2^30,
        // so that the kernel's int thread indices never overflow.
        const long long wanted =
            static_cast<long long>(list.index ? (list.threads > 0 ? list.threads : 1) : list.count) * lanes;
        const int threads = static_cast<int>(wanted < (1ll << 30) ? wanted : (1ll << 30));
        forEachSelectedOnLanesKernel<<<(threads + kBlockSize - 1) / kBlockSize, kBlockSize>>>(
            list.index, list.deviceCount, list.count, lanes, f);
        cudaAfterLaunch(name);
        return;
#else
        throwNoCuda(name);
#endif
    }
    const int* index = list.index;
    const Lanes one{0, lanes};
    auto each = [&](int64_t k) { f(index ? index[k] : static_cast<int>(k), one); };
    ThreadPool::global().forEach(list.count, kCpuGrain, each);
}

// f(i) for every i of the list (a SPH_LAMBDA): one lane each.
template <class F>
struct OneLane {
    F f;
    SPH_HOST_DEVICE void operator()(int i, Lanes) const { f(i); }
};
template <class F>
void parallelForSelected(Backend backend, const char* name, const IndexList& list, F f) {
    parallelForSelected(backend, name, list, 1, OneLane<F>{f});
}

class IndexSelection {
public:
    explicit IndexSelection(Backend backend = Backend::Cpu);
    ~IndexSelection();
    IndexSelection(IndexSelection&& o) noexcept { swap(o); }
    IndexSelection& operator=(IndexSelection&& o) noexcept {
        swap(o);
        return *this;
    }

    // Selects the i in [0, n) with pred(i) (a SPH_LAMBDA).
    template <class Pred>
    IndexList select(const char* name, int n, Pred pred) {
        m_n = n;
        m_count = 0;
        if (n <= 0) return view();
        m_indices.resize(static_cast<size_t>(n));  // room for all: no read-back to size it
        if (m_backend == Backend::Cuda) {
#if defined(__CUDACC__)
            beginDeviceSelection();
            selectIndicesKernel<<<(n + kBlockSize - 1) / kBlockSize, kBlockSize>>>(n, pred, m_indices.data(),
                                                                                   m_counter.data());
            cudaAfterLaunch(name);
            endDeviceSelection();
            return view();
#else
            throwNoCuda(name);
#endif
        }
        constexpr int kChunk = 4096;
        const int chunks = (n + kChunk - 1) / kChunk;
        std::vector<int> start(static_cast<size_t>(chunks) + 1, 0);
        ThreadPool& pool = ThreadPool::global();
        auto count = [&](int64_t c) {
            const int b = static_cast<int>(c) * kChunk, e = std::min(n, b + kChunk);
            int k = 0;
            for (int i = b; i < e; ++i) k += pred(i) ? 1 : 0;
            start[c + 1] = k;
        };
        pool.forEach(chunks, 1, count);
        for (int c = 0; c < chunks; ++c) start[c + 1] += start[c];
        m_count = start[chunks];
        int* out = m_indices.data();
        auto write = [&](int64_t c) {
            const int b = static_cast<int>(c) * kChunk, e = std::min(n, b + kChunk);
            int k = start[c];
            for (int i = b; i < e; ++i)
                if (pred(i)) out[k++] = i;
        };
        pool.forEach(chunks, 1, write);
        return view();
    }

    IndexList view() const;
    // The last selection's count (on CUDA it waits for the device).
    int count() const;
    size_t bytes() const { return m_indices.size() * sizeof(int); }

private:
    void beginDeviceSelection();  // the count zeroed, the pass threads from the last count
    void endDeviceSelection();    // the count copied to the host, asynchronously
    void swap(IndexSelection& o) noexcept;

    Backend m_backend = Backend::Cpu;
    Buffer<int> m_indices;
    Buffer<int> m_counter;     // CUDA: the selected count
    int* m_pinned = nullptr;   // CUDA: its asynchronous copy on the host
    int m_n = 0, m_count = 0;  // CPU: the count
    int m_threads = 0;         // CUDA: threads of a pass over the selection
};

}  // namespace orilla
