// parallelFor and reduce: the one way per-particle work is launched. The same lambda (written
// with SPH_LAMBDA, capturing views by value) becomes a CUDA kernel on the CUDA backend or runs on
// the CPU thread pool. Reductions combine fixed chunks in a fixed order, so their results are
// bit-identical whatever the CPU thread count (and run to run on one GPU).
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "sim/core/backend.h"
#include "sim/core/error.h"
#include "sim/core/thread_pool.h"

#if defined(__CUDACC__)
#include <cuda_runtime.h>
#endif

namespace orilla {

// Chunk of a CPU reduction: fixed, never derived from the thread count (determinism).
constexpr int kReduceChunk = 2048;
constexpr int kCpuGrain = 512;
// CUDA's launch geometry (on the host too: reduceAlike adds in its order on the CPU).
constexpr int kBlockSize = 256;
constexpr int kReduceBlocks = 512;

// reduceKernel's blocks for n values (at least one: n = 0 gives the identity).
inline int reduceBlockCount(int n) {
    const int blocks = (n + kBlockSize - 1) / kBlockSize;
    return blocks > kReduceBlocks ? kReduceBlocks : (blocks < 1 ? 1 : blocks);
}

#if defined(__CUDACC__)
void cudaCheck(cudaError_t err, const char* what, const char* file, int line);
#define CUDA_CHECK(call) ::orilla::cudaCheck((call), #call, __FILE__, __LINE__)

template <class F>
__global__ void parallelForKernel(int n, F f) {
    int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) f(i);
}

// The block's values combined in a fixed tree order; the result is thread 0's.
template <class T, class Combine>
__device__ T blockCombine(T acc, Combine combine) {
    __shared__ alignas(16) unsigned char raw[kBlockSize * sizeof(T)];
    T* s = reinterpret_cast<T*>(raw);
    s[threadIdx.x] = acc;
    __syncthreads();
    for (int stride = kBlockSize / 2; stride > 0; stride >>= 1) {
        if (static_cast<int>(threadIdx.x) < stride)
            s[threadIdx.x] = combine(s[threadIdx.x], s[threadIdx.x + stride]);
        __syncthreads();
    }
    return s[0];
}

template <class T, class Map, class Combine>
__global__ void reduceKernel(int n, T identity, Map map, Combine combine, T* partials) {
    T acc = identity;
    for (int i = blockIdx.x * kBlockSize + threadIdx.x; i < n; i += gridDim.x * kBlockSize)
        acc = combine(acc, map(i));
    acc = blockCombine(acc, combine);
    if (threadIdx.x == 0) partials[blockIdx.x] = acc;
}

// One block: the partials of reduceKernel into *out (thread t takes partials t, t + 256, ...).
template <class T, class Combine>
__global__ void combinePartialsKernel(int count, T identity, Combine combine, const T* partials, T* out) {
    T acc = identity;
    for (int i = threadIdx.x; i < count; i += kBlockSize) acc = combine(acc, partials[i]);
    acc = blockCombine(acc, combine);
    if (threadIdx.x == 0) *out = acc;
}

// Scratch for reduction partials (device) and their read-back (pinned host), and the event that
// marks the end of the read-back.
void* cudaReduceScratch(size_t bytes, void** pinnedHost);
cudaEvent_t cudaReduceEvent();
void cudaAfterLaunch(const char* name);

// reduceKernel over n values into the shared scratch: returns the partials (device memory), with
// their count and the pinned host room for their read-back.
template <class T, class Map, class Combine>
T* launchReducePartials(const char* name, int n, T identity, Map map, Combine combine, int& blocks,
                        void*& pinned) {
    blocks = reduceBlockCount(n);
    T* partials = static_cast<T*>(cudaReduceScratch(blocks * sizeof(T), &pinned));
    reduceKernel<<<blocks, kBlockSize>>>(n, identity, map, combine, partials);
    cudaAfterLaunch(name);
    return partials;
}
#endif

[[noreturn]] void throwNoCuda(const char* name);

template <class F>
void parallelFor(Backend backend, const char* name, int n, F f) {
    if (n <= 0) return;
    if (backend == Backend::Cuda) {
#if defined(__CUDACC__)
        parallelForKernel<<<(n + kBlockSize - 1) / kBlockSize, kBlockSize>>>(n, f);
        cudaAfterLaunch(name);
        return;
#else
        throwNoCuda(name);
#endif
    }
    auto each = [&f](int64_t i) { f(static_cast<int>(i)); };
    ThreadPool::global().forEach(n, kCpuGrain, each);
}

// A reduction whose value the host reads later. On CUDA the block partials are copied into
// pinned memory asynchronously and get() waits for that copy only, so the host can queue more
// work (PCISPH queues the pressure forces) before it needs the value and the device never idles
// waiting for the host. One pending reduction at a time: they share the scratch.
template <class T, class Combine>
class PendingReduction {
public:
    PendingReduction(T value, Combine combine) : m_value(value), m_combine(combine) {}
    PendingReduction(T identity, Combine combine, const T* pinned, int blocks)
        : m_value(identity), m_combine(combine), m_pinned(pinned), m_blocks(blocks) {}
    T get() {
#if defined(__CUDACC__)
        if (m_pinned) {
            CUDA_CHECK(cudaEventSynchronize(cudaReduceEvent()));
            for (int b = 0; b < m_blocks; ++b) m_value = m_combine(m_value, m_pinned[b]);
            m_pinned = nullptr;
        }
#endif
        return m_value;
    }

private:
    T m_value;
    Combine m_combine;
    const T* m_pinned = nullptr;
    int m_blocks = 0;
};

template <class T, class Map, class Combine>
PendingReduction<T, Combine> reduceAsync(Backend backend, const char* name, int n, T identity,
                                         Map map, Combine combine) {
    static_assert(std::is_trivially_copyable_v<T>, "reduction values are copied between devices");
    if (n <= 0) return PendingReduction<T, Combine>(identity, combine);
    if (backend == Backend::Cuda) {
#if defined(__CUDACC__)
        int blocks = 0;
        void* pinned = nullptr;
        T* partials = launchReducePartials(name, n, identity, map, combine, blocks, pinned);
        CUDA_CHECK(cudaMemcpyAsync(pinned, partials, blocks * sizeof(T), cudaMemcpyDeviceToHost));
        CUDA_CHECK(cudaEventRecord(cudaReduceEvent()));
        return PendingReduction<T, Combine>(identity, combine, static_cast<const T*>(pinned), blocks);
#else
        throwNoCuda(name);
#endif
    }
    const int chunks = (n + kReduceChunk - 1) / kReduceChunk;
    std::vector<T> partial(chunks, identity);
    struct Ctx {
        Map* map;
        Combine* combine;
        T* partial;
        int n;
    } ctx{&map, &combine, partial.data(), n};
    ThreadPool::global().run(
        chunks, 1,
        [](void* p, int64_t b, int64_t e) {
            Ctx& c = *static_cast<Ctx*>(p);
            for (int64_t k = b; k < e; ++k) {
                int begin = static_cast<int>(k) * kReduceChunk;
                int end = begin + kReduceChunk < c.n ? begin + kReduceChunk : c.n;
                T acc = c.partial[k];
                for (int i = begin; i < end; ++i) acc = (*c.combine)(acc, (*c.map)(i));
                c.partial[k] = acc;
            }
        },
        &ctx);
    T acc = identity;
    for (int k = 0; k < chunks; ++k) acc = combine(acc, partial[k]);
    return PendingReduction<T, Combine>(acc, combine);
}

template <class T, class Map, class Combine>
T reduce(Backend backend, const char* name, int n, T identity, Map map, Combine combine) {
    return reduceAsync(backend, name, n, identity, map, combine).get();
}

// reduce() with the same bits on both backends, for sums that enter the state (the dynamic
// bodies' loads: a float sum in CUDA's tree order against the CPU's chunk order differed in its
// last bits, and a floating box then drifted apart on the two backends by 3e-2 spacings in 60
// steps). The CPU adds in CUDA's order: reduceKernel's thread t of block b takes i = b kBlockSize
// + t, then every blocks x kBlockSize, from the identity; each block's tree (blockCombine); then
// the blocks in order from the identity (PendingReduction::get). Bit-identical at any thread
// count as well; it holds kBlockSize partial values a block, so use it for small T.
template <class T, class Map, class Combine>
T reduceAlike(Backend backend, const char* name, int n, T identity, Map map, Combine combine) {
    if (backend == Backend::Cuda || n <= 0) return reduce(backend, name, n, identity, map, combine);
    const int blocks = reduceBlockCount(n), stride = blocks * kBlockSize;
    std::vector<T> partial(blocks, identity);
    auto block = [&](int64_t b) {
        std::vector<T> s(kBlockSize, identity);
        for (int t = 0; t < kBlockSize; ++t) {
            T acc = identity;
            for (int i = static_cast<int>(b) * kBlockSize + t; i < n; i += stride) acc = combine(acc, map(i));
            s[t] = acc;
        }
        for (int w = kBlockSize / 2; w > 0; w >>= 1)
            for (int t = 0; t < w; ++t) s[t] = combine(s[t], s[t + w]);
        partial[b] = s[0];
    };
    ThreadPool::global().forEach(blocks, 1, block);
    T acc = identity;
    for (int b = 0; b < blocks; ++b) acc = combine(acc, partial[b]);
    return acc;
}

// The reduction's value written to *out, in the backend's memory, without a read-back: on CUDA a
// second kernel combines the block partials (in a fixed order: the same value run to run), so a
// later kernel can read the value where it lies and the host can fetch several with one copy
// (the end state's statistics: one round trip a step, not two). On the CPU, *out = reduce(...).
template <class T, class Map, class Combine>
void reduceInto(Backend backend, const char* name, int n, T identity, Map map, Combine combine, T* out) {
    static_assert(std::is_trivially_copyable_v<T>, "reduction values are copied between devices");
    if (backend == Backend::Cuda) {
#if defined(__CUDACC__)
        int blocks = 0;
        void* pinned = nullptr;
        T* partials = launchReducePartials(name, n, identity, map, combine, blocks, pinned);
        combinePartialsKernel<<<1, kBlockSize>>>(blocks, identity, combine, partials, out);
        cudaAfterLaunch(name);
        return;
#else
        throwNoCuda(name);
#endif
    }
    *out = reduce(backend, name, n, identity, map, combine);
}

}  // namespace orilla
