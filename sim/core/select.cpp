// IndexSelection's buffers and, on CUDA, its device count and the count's pinned copy.
#include "sim/core/select.h"

#include <algorithm>
#include <cstdint>
#include <utility>

#if defined(ORILLA_WITH_CUDA)
#include <cuda_runtime.h>
#endif

namespace orilla {

namespace {
// A count with its margin: a quarter more and 1024, so that a growing count (a wave reaching the
// walls) grows the buffer a few times, not every step, and the threads of a pass cover the next
// count unless it grows beyond that.
int64_t withMargin(int count) { return int64_t(count) + count / 4 + 1024; }
}  // namespace

IndexSelection::IndexSelection(Backend backend) : m_backend(backend) {
    m_indices.setBackend(backend);
    m_bits.setBackend(backend);
    m_counter.setBackend(backend);
}

IndexSelection::~IndexSelection() {
#if defined(ORILLA_WITH_CUDA)
    if (m_pinned) cudaFreeHost(m_pinned);  // never throws from a destructor
#endif
}

void IndexSelection::swap(IndexSelection& o) noexcept {
    std::swap(m_backend, o.m_backend);
    m_indices.swap(o.m_indices);
    m_bits.swap(o.m_bits);
    m_counter.swap(o.m_counter);
    std::swap(m_pinned, o.m_pinned);
    std::swap(m_n, o.m_n);
    std::swap(m_count, o.m_count);
    std::swap(m_threads, o.m_threads);
}

IndexList IndexSelection::view() const {
    if (m_backend == Backend::Cuda)
        return IndexList{m_indices.data(), m_n, m_counter.data(), m_threads, room(), m_bits.data()};
    return IndexList{m_indices.data(), m_count, nullptr, m_count, room(), nullptr};
}

int IndexSelection::count() const {
    if (m_backend != Backend::Cuda || !m_pinned || m_n == 0) return m_count;
    memory::synchronize(m_backend);
    return *m_pinned;
}

void IndexSelection::makeRoom(int count) {
    if (count <= room() && !m_indices.empty()) return;
    const int64_t wanted = std::max<int64_t>(kFirstRoom, withMargin(count));
    m_indices.resize(static_cast<size_t>(std::min<int64_t>(std::max(m_n, count), wanted)));
}

void IndexSelection::beginDeviceSelection() {
#if defined(ORILLA_WITH_CUDA)
    if (!m_pinned) {
        CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&m_pinned), sizeof(int)));
        *m_pinned = m_n;  // no count yet: a thread per index
    }
    if (m_counter.size() != 1) m_counter.resize(1);
    const size_t words = (static_cast<size_t>(m_n) + 31) / 32;
    if (m_bits.size() < words) {
        memory::synchronize(m_backend);  // passes still queued may read the bits it replaces
        m_bits.resize(words);
    }
    // The last selection's count, copied back while the step ran (a value being written is
    // either the old or the new one, and either is only a thread count), with a quarter to spare.
    int last = *m_pinned;
    if (m_indices.empty()) {
        makeRoom(0);  // the first selection: no count yet (the pinned value is n, for the threads)
    } else if (last > room()) {
        // The last selection overflowed (its passes walked the bits), or before the first count
        // came back this is still n: wait for the count, and for the passes still reading the
        // buffer it replaces.
        memory::synchronize(m_backend);
        last = *m_pinned;
        makeRoom(last);
    }
    m_threads = static_cast<int>(std::min<int64_t>(m_n, std::max<int64_t>(1, withMargin(last))));
    CUDA_CHECK(cudaMemsetAsync(m_counter.data(), 0, sizeof(int)));
#endif
}

void IndexSelection::endDeviceSelection() {
#if defined(ORILLA_WITH_CUDA)
    CUDA_CHECK(cudaMemcpyAsync(m_pinned, m_counter.data(), sizeof(int), cudaMemcpyDeviceToHost));
#endif
}

}  // namespace orilla
