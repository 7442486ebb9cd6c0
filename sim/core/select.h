// IndexSelection: the indices i in [0, n) for which a predicate holds, in a buffer of the
// backend, for passes that have work only for a few particles (the wall terms: a particle
// beyond the support of every wall skips its term, and over all particles such a kernel ran
// warps in which a few lanes walked the walls and the rest idled).
//
// The CPU fills it in index order (chunk counts, a prefix, then each chunk's indices: the same
// at any thread count). On CUDA each selecting warp takes its slots with one atomic add, so the
// order varies from run to run: use it only for passes whose per-index results do not depend on
// the order in which the indices run (each writes its own particle and reads nothing another
// writes), which then stay bit for bit what a pass over every index gives.
//
// On CUDA the count stays on the device: the selection and the passes over it are queued without
// waiting for the host (a read-back of the count before the step's first pass cost the 100k step
// 0.1 ms on an H200). The passes' kernels loop over the device's count with as many threads as
// the last selection had indices (read back asynchronously), so any thread count is correct.
//
// The buffer holds the last count and a quarter more, not n (4 B a particle, the largest array
// of the lean Akinci step after the fluid's): on CUDA a selection may then find more indices
// than it has room for before the host knows the count. It also writes one bit per index (n / 8
// bytes), and a pass over a selection that overflowed walks every index by its bit instead: the
// same indices, so the same results. The host grows the buffer before the next selection.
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
    int room = 0;                      // CUDA: indices the buffer holds
    const unsigned* bits = nullptr;    // CUDA: bit i of the selection, where the count passed room
};

#if defined(__CUDACC__)
// One atomic add per warp, its indices in ascending order (kBlockSize is a multiple of 32, so
// every warp is whole); slots past `room` are counted but not written.
template <class Pred>
__global__ void selectIndicesKernel(int n, Pred pred, int* out, int room, unsigned* bits, int* count) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    const bool selected = i < n && pred(i);
    const unsigned warp = __ballot_sync(0xffffffffu, selected);
    const int lane = threadIdx.x & 31;
    if (lane == 0 && i < n) bits[i >> 5] = warp;
    int first = 0;
    if (lane == 0 && warp) first = atomicAdd(count, __popc(warp));
    first = __shfl_sync(0xffffffffu, first, 0);
    const int k = first + __popc(warp & ((1u << lane) - 1u));
    if (selected && k < room) out[k] = i;
}

// A group of `lanes` threads per index (lanes.h); every lane of a group takes the same k, so a
// group is always whole (its shuffles name only its own lanes). index null: the identity over n.
// f is called from one place, with the mode decided before the loop: the wall terms inline into
// f, and a second inlined copy (one loop per mode) took Perea-Cordero's box kernels from 52-54 to
// 63-70 registers and its 1M step 1-2 % slower on an H100; a test of the mode inside the loop
// took Akinci's from 39 to 44-45 (docs/BENCHMARKS.md).
template <class F>
__global__ void forEachSelectedOnLanesKernel(IndexList list, int lanes, F f) {
    const int t = blockIdx.x * blockDim.x + threadIdx.x;
    const Lanes group = lanesOfThread(threadIdx.x, lanes);
    const int stride = gridDim.x * blockDim.x / lanes;
    const int* index = list.index;
    const unsigned* bits = nullptr;
    int end = list.count;
    if (index) {
        const int c = *list.deviceCount;
        if (c <= list.room) {
            end = c;
        } else {  // more indices than room (the count outgrew the last one's margin): by the bits
            bits = list.bits;
            index = nullptr;
        }
    }
    Lanes item = group;
    for (int k = t / lanes; k < end; k += stride) {
        if (bits && !((bits[k >> 5] >> (k & 31)) & 1u)) continue;
        item.row = bits ? -1 : k;
        f(index ? index[k] : k, item);
    }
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
        forEachSelectedOnLanesKernel<<<(threads + kBlockSize - 1) / kBlockSize, kBlockSize>>>(list, lanes, f);
        cudaAfterLaunch(name);
        return;
#else
        throwNoCuda(name);
#endif
    }
    const int* index = list.index;
    auto each = [&](int64_t k) {
        const int row = static_cast<int>(k);
        f(index ? index[k] : row, Lanes{0, lanes, 1u, row});
    };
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
        if (m_backend == Backend::Cuda) {
#if defined(__CUDACC__)
            beginDeviceSelection();
            selectIndicesKernel<<<(n + kBlockSize - 1) / kBlockSize, kBlockSize>>>(
                n, pred, m_indices.data(), room(), m_bits.data(), m_counter.data());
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
        makeRoom(m_count);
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
    // Indices the buffer holds before a CUDA selection falls back to its bits (the first one:
    // kFirstRoom, or n where smaller).
    int room() const { return static_cast<int>(m_indices.size()); }
    static constexpr int kFirstRoom = 1024;
    size_t bytes() const { return m_indices.size() * sizeof(int) + m_bits.size() * sizeof(unsigned); }

private:
    void makeRoom(int count);     // room for count and a quarter more (at most n), never less
    void beginDeviceSelection();  // room from the last count, the count zeroed, the pass threads
    void endDeviceSelection();    // the count copied to the host, asynchronously
    void swap(IndexSelection& o) noexcept;

    Backend m_backend = Backend::Cpu;
    Buffer<int> m_indices;
    Buffer<unsigned> m_bits;   // CUDA: one bit per index, for a selection past room()
    Buffer<int> m_counter;     // CUDA: the selected count
    int* m_pinned = nullptr;   // CUDA: its asynchronous copy on the host
    int m_n = 0, m_count = 0;  // CPU: the count
    int m_threads = 0;         // CUDA: threads of a pass over the selection
};

}  // namespace orilla
