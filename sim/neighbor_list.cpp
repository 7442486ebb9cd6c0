#include "sim/neighbor_list.h"

#include <cmath>

#include "sim/core/parallel.h"

namespace orilla {

NeighborList::NeighborList(Backend backend, int n, int capacity, bool storeGradients)
    : m_backend(backend), m_n(n), m_capacity(capacity) {
    m_count.setBackend(backend);
    m_index.setBackend(backend);
    m_count.resize(n);
    m_count.zero();
    m_index.resize(static_cast<size_t>(n) * capacity);
    m_gradFactor.setBackend(backend);
    if (storeGradients) m_gradFactor.resize(static_cast<size_t>(n) * capacity);
}

int NeighborList::overflowing() const {
    if (m_capacity == 0) return 0;
    const int* count = m_count.data();
    const int capacity = m_capacity;
    return reduce(
        m_backend, "neighbour_list.overflow", m_n, 0,
        SPH_LAMBDA(int i) { return count[i] > capacity ? 1 : 0; },
        SPH_LAMBDA(int a, int b) { return a + b; });
}

int neighborListCapacity(float supportRadius, float spacing, int dimension, float headroom) {
    const int r = static_cast<int>(std::ceil(supportRadius / spacing));
    const double r2 = double(supportRadius) * supportRadius;
    int points = 0;
    for (int iz = -r; iz <= r; ++iz)
        for (int iy = (dimension == 3 ? -r : 0); iy <= (dimension == 3 ? r : 0); ++iy)
            for (int ix = -r; ix <= r; ++ix) {
                const double d2 = (double(ix) * ix + double(iy) * iy + double(iz) * iz) * spacing * spacing;
                if (d2 < r2) ++points;
            }
    return static_cast<int>(std::ceil(headroom * points));
}

}  // namespace orilla
