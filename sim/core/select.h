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
#pragma once

#include <memory>
#include <vector>

#include "sim/core/memory.h"
#include "sim/core/parallel.h"
#include "sim/core/platform.h"

namespace orilla {

// What a pass captures: index k of the selection (all of [0, n) without one).
struct IndexList {
    const int* index = nullptr;  // null: the identity
    int count = 0;
    SPH_HOST_DEVICE int operator[](int k) const { return index ? index[k] : k; }
};

#if defined(__CUDACC__)
template <class Pred>
__global__ void selectIndicesKernel(int n, Pred pred, int* out, int* count, int capacity) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n && pred(i)) {
        const int k = atomicAdd(count, 1);
        if (k < capacity) out[k] = i;
    }
}
#endif

class IndexSelection {
public:
    explicit IndexSelection(Backend backend = Backend::Cpu) : m_backend(backend) {
        m_indices.setBackend(backend);
        m_counter.setBackend(backend);
    }

    // Selects the i in [0, n) with pred(i) (a SPH_LAMBDA; one read-back of the count on CUDA).
    template <class Pred>
    IndexList select(const char* name, int n, Pred pred) {
        m_count = 0;
        if (n <= 0) return view();
        if (m_backend == Backend::Cuda) {
#if defined(__CUDACC__)
            if (m_counter.size() != 1) m_counter.resize(1);
            for (int attempt = 0; attempt < 2; ++attempt) {
                m_counter.zero();
                const int capacity = static_cast<int>(m_indices.size());
                selectIndicesKernel<<<(n + kBlockSize - 1) / kBlockSize, kBlockSize>>>(
                    n, pred, m_indices.data(), m_counter.data(), capacity);
                cudaAfterLaunch(name);
                memory::copyToHost(m_backend, &m_count, m_counter.data(), sizeof(int));
                if (m_count <= capacity) break;
                // Grown with an eighth to spare (capped at n), then selected again.
                m_indices.resize(std::min<size_t>(n, static_cast<size_t>(m_count) + m_count / 8 + 64));
            }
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
        if (m_indices.size() < static_cast<size_t>(m_count))
            m_indices.resize(std::min<size_t>(n, static_cast<size_t>(m_count) + m_count / 8 + 64));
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

    IndexList view() const { return IndexList{m_indices.data(), m_count}; }
    size_t bytes() const { return m_indices.size() * sizeof(int); }

private:
    Backend m_backend;
    Buffer<int> m_indices;
    Buffer<int> m_counter;  // CUDA: the selected count
    int m_count = 0;
};

}  // namespace orilla
