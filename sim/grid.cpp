// Passes of the neighbour search: cell keys, stable sort by cell (a counting sort on the CPU, CUB's
// radix sort on CUDA; both stable, so the order is deterministic), the cellStart prefix array and
// the gather that reorders particle arrays.
#include "sim/grid.h"

#include <cmath>
#include <vector>

#include "sim/core/error.h"
#include "sim/core/parallel.h"

#if defined(__CUDACC__)
#include <cub/device/device_radix_sort.cuh>
#endif

namespace orilla {

GridGeometry GridGeometry::make(Vec3 lo, Vec3 hi, float supportRadius, int dimension,
                                CellSize cells) {
    GridGeometry g;
    const float cellSize = cells == CellSize::HalfSupport     ? 0.5f * supportRadius
                           : cells == CellSize::DoubleSupport ? 2.f * supportRadius
                                                              : supportRadius;
    g.reach = cells == CellSize::HalfSupport ? 2 : (cells == CellSize::DoubleSupport ? 0 : 1);
    g.cellSize = cellSize;
    g.invCellSize = 1.f / cellSize;
    g.origin = Vec3{lo.x - cellSize, dimension == 3 ? lo.y - cellSize : 0.f, lo.z - cellSize};
    auto count = [&](float a, float b) {
        return static_cast<int>(std::ceil((b - a) / cellSize)) + 2;
    };
    g.nx = count(lo.x, hi.x);
    g.ny = dimension == 3 ? count(lo.y, hi.y) : 1;
    g.nz = count(lo.z, hi.z);
    const double total = double(g.nx) * g.ny * g.nz;
    if (total > 2e9)
        throw Error("domain: the neighbour grid would need " + std::to_string(total) +
                    " cells; shrink the domain or enlarge the particle spacing");
    return g;
}

NeighborGrid::NeighborGrid(Backend backend, const GridGeometry& geometry)
    : m_backend(backend), m_geometry(geometry) {
    for (Buffer<int>* b : {&m_cellStart, &m_keys, &m_order, &m_sortedKeys, &m_iota})
        b->setBackend(backend);
    m_sortTemp.setBackend(backend);
    m_cellStart.resize(static_cast<size_t>(geometry.cellCount()) + 1);
}

void NeighborGrid::build(const Vec4* positions, int n, SortScratch scratch) {
    const int cells = m_geometry.cellCount();
    if (n == 0) {
        m_cellStart.zero();
        return;
    }
    // The keys and the permutation (and on CUDA the sorted keys and the identity): n ints each,
    // in the lent scratch or in the grid's own buffers.
    int* lent = scratch.ints;
    auto ints = [&](Buffer<int>& own, int k) {
        if (lent) return lent + static_cast<size_t>(k) * n;
        own.resize(n);
        return own.data();
    };
    int* keys = ints(m_keys, 0);
    int* order = ints(m_order, 1);
    m_orderPtr = order;
    const GridGeometry g = m_geometry;
    parallelFor(m_backend, "grid.keys", n, SPH_LAMBDA(int i) {
        const Vec4 p = positions[i];
        keys[i] = g.cellOf(Vec3{p.x, p.y, p.z});
    });
    int* cellStart = m_cellStart.data();

    if (m_backend == Backend::Cpu) {
        // Counting sort: histogram, exclusive prefix (which is cellStart), stable scatter.
        std::vector<int> count(static_cast<size_t>(cells) + 1, 0);
        for (int i = 0; i < n; ++i) ++count[keys[i] + 1];
        for (int c = 0; c < cells; ++c) count[c + 1] += count[c];
        for (int c = 0; c <= cells; ++c) cellStart[c] = count[c];
        for (int i = 0; i < n; ++i) order[count[keys[i]]++] = i;
        return;
    }
#if defined(__CUDACC__)
    int* sortedKeys = ints(m_sortedKeys, 2);
    int* iota = ints(m_iota, 3);
    parallelFor(m_backend, "grid.iota", n, SPH_LAMBDA(int i) { iota[i] = i; });
    int endBit = 1;
    while (endBit < 32 && (1ll << endBit) <= cells) ++endBit;
    size_t tempBytes = 0;
    CUDA_CHECK(
        cub::DeviceRadixSort::SortPairs(nullptr, tempBytes, keys, sortedKeys, iota, order, n, 0, endBit));
    void* temp = scratch.temp;
    if (tempBytes > scratch.tempBytes || !temp) {
        if (m_sortTemp.size() < tempBytes) m_sortTemp.resize(tempBytes);
        temp = m_sortTemp.data();
    }
    CUDA_CHECK(cub::DeviceRadixSort::SortPairs(temp, tempBytes, keys, sortedKeys, iota, order, n, 0, endBit));
    const int* sorted = sortedKeys;
    // cellStart[c] = first sorted index with key >= c, one thread per cell (a binary search of
    // the sorted keys): parallel over the cells, however many of them are empty.
    parallelFor(m_backend, "grid.cellStart", cells + 1, SPH_LAMBDA(int c) {
        int lo = 0, hi = n;
        while (lo < hi) {
            const int mid = (lo + hi) >> 1;
            if (sorted[mid] < c) lo = mid + 1;
            else hi = mid;
        }
        cellStart[c] = lo;
    });
#else
    throwNoCuda("grid.sort");
#endif
}

void NeighborGrid::releaseSortBuffers() {
    for (Buffer<int>* b : {&m_keys, &m_order, &m_sortedKeys, &m_iota}) b->resize(0);
    m_sortTemp.resize(0);
    m_orderPtr = nullptr;
}

template <class T>
void gather(Backend backend, const int* order, const T* src, T* dst, int n) {
    parallelFor(backend, "grid.gather", n, SPH_LAMBDA(int i) { dst[i] = src[order[i]]; });
}

template void gather<Vec4>(Backend, const int*, const Vec4*, Vec4*, int);
template void gather<float>(Backend, const int*, const float*, float*, int);
template void gather<int>(Backend, const int*, const int*, int*, int);
template void gather<uint32_t>(Backend, const int*, const uint32_t*, uint32_t*, int);

}  // namespace orilla
