// GhostList's storage (the view and the recording are in ghost_fluid.h).
#include <algorithm>

#include "sim/boundary/ghost_fluid.h"
#include "sim/core/parallel.h"

namespace orilla {

GhostList::GhostList(Backend backend) : m_backend(backend) {
    m_count.setBackend(backend);
    m_entry.setBackend(backend);
}

void GhostList::reserve(int rows, int lanes, int perStream) {
    if (rows <= m_rows && lanes == m_lanes && perStream == m_perStream) return;
    // Passes still queued on the device may read the buffers being replaced.
    memory::synchronize(m_backend);
    m_rows = std::max(rows, m_lanes == lanes && m_perStream == perStream ? m_rows : 0);
    m_lanes = lanes;
    m_perStream = perStream;
    const size_t streams = static_cast<size_t>(m_rows) * m_lanes;
    m_count.resize(streams);
    m_count.zero();
    m_entry.resize(streams * m_perStream);
}

GhostListView GhostList::view(bool record, bool atPrediction) {
    if (m_rows == 0 || m_perStream == 0) return GhostListView::unstored(atPrediction);
    const bool slotMajor = m_backend == Backend::Cuda;
    const int streams = m_rows * m_lanes;
    return GhostListView{m_count.data(), m_entry.data(),      m_rows,
                         m_lanes,        m_perStream,         slotMajor ? 1 : m_perStream,
                         slotMajor ? streams : 1, record, atPrediction};
}

int GhostList::overflowing(int rows) const {
    if (m_rows == 0) return 0;
    const int* count = m_count.data();
    const int perStream = m_perStream;
    return reduce(
        m_backend, "ghost_list.overflow", std::min(rows, m_rows) * m_lanes, 0,
        SPH_LAMBDA(int s) { return count[s] > perStream ? 1 : 0; },
        SPH_LAMBDA(int a, int b) { return a + b; });
}

}  // namespace orilla
