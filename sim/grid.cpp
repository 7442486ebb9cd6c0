// Passes of the neighbour search: cell keys, stable sort by cell (a counting sort on the CPU, CUB's
// radix sort on CUDA; both stable, so the order is deterministic), the cells' particle ranges
// (GridView) and the gather that reorders particle arrays.
#include "sim/grid.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/core/thread_pool.h"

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
    // The cells and the rows' offsets (nx + 1 a row) are indexed with ints.
    const double total = double(g.nx + 1) * g.ny * g.nz;
    if (total > 2e9)
        throw Error("domain: the neighbour grid would need " + std::to_string(total) +
                    " cells; shrink the domain or enlarge the particle spacing");
    return g;
}

NeighborGrid::NeighborGrid(Backend backend, const GridGeometry& geometry)
    : m_backend(backend), m_geometry(geometry) {
    for (Buffer<int>* b : {&m_rowStart, &m_cellStart, &m_keys, &m_order, &m_sortedKeys, &m_iota})
        b->setBackend(backend);
    m_cellOffset.setBackend(backend);
    m_sortTemp.setBackend(backend);
    // Empty cells until the first build.
    m_rowStart.resize(static_cast<size_t>(geometry.ny) * geometry.nz + 1);
    m_cellOffset.resize(static_cast<size_t>(geometry.ny) * geometry.nz * (geometry.nx + 1));
    m_rowStart.zero();
    m_cellOffset.zero();
}

namespace {
// The first sorted index whose key is >= cell c: from a host prefix (the CPU's counting sort), or
// a binary search of the sorted keys (CUDA), parallel over the cells however many are empty.
struct CellStarts {
    const int* prefix = nullptr;
    const int* sorted = nullptr;
    int n = 0;
    SPH_HOST_DEVICE int operator()(int c) const { return prefix ? prefix[c] : search(c, 0, n); }
    // The same within [lo, hi), a range known to hold it (a row's particles: most rows of a
    // tank are empty, so most cells search nothing; one search of all n keys per cell cost the
    // 1M step 0.2 ms on an H200).
    SPH_HOST_DEVICE int search(int c, int lo, int hi) const {
        while (lo < hi) {
            const int mid = (lo + hi) >> 1;
            if (sorted[mid] < c)
                lo = mid + 1;
            else
                hi = mid;
        }
        return lo;
    }
};

// The compact ranges from the cells' 32-bit starts, or the 32-bit prefix itself when a row holds
// more particles than a 16-bit offset reaches (a free function: nvcc's extended lambdas may not
// live in a private member). Returns whether the prefix was kept.
bool setCellRanges(Backend backend, const GridGeometry& g, CellStarts start, Buffer<int>& rowStarts,
                   Buffer<uint16_t>& offsets, Buffer<int>& cellStarts) {
    const int cells = g.cellCount(), rows = g.ny * g.nz, nx = g.nx;
    // A row beyond the offsets is possible only with more particles than they reach.
    const bool wide = start.n > GridView::kMaxRowParticles &&
                      reduce(
                          backend, "grid.row_max", rows, 0,
                          SPH_LAMBDA(int r) { return start((r + 1) * nx) - start(r * nx); },
                          SPH_LAMBDA(int a, int b) { return a > b ? a : b; }) > GridView::kMaxRowParticles;
    cellStarts.resize(wide ? static_cast<size_t>(cells) + 1 : 0);
    rowStarts.resize(wide ? 0 : static_cast<size_t>(rows) + 1);
    offsets.resize(wide ? 0 : static_cast<size_t>(rows) * (nx + 1));
    int* cellStart = cellStarts.data();
    int* rowStart = rowStarts.data();
    uint16_t* offset = offsets.data();
    if (backend == Backend::Cpu) {
        // Sequential passes over the host prefix, as fast as copying it (a pass per cell with a
        // division each cost the 100k step 1 ms).
        const int* prefix = start.prefix;
        if (wide) {
            std::copy(prefix, prefix + cells + 1, cellStart);
            return true;
        }
        auto row = [&](int64_t r) {
            const int* cell = prefix + static_cast<size_t>(r) * nx;  // cell[nx]: the next row's start
            rowStart[r] = cell[0];
            for (int x = 0; x <= nx; ++x)
                offset[static_cast<size_t>(r) * (nx + 1) + x] = static_cast<uint16_t>(cell[x] - cell[0]);
        };
        ThreadPool::global().forEach(rows, 64, row);
        rowStart[rows] = prefix[cells];
        return false;
    }
    if (wide) {
        parallelFor(
            backend, "grid.cellStart", cells + 1, SPH_LAMBDA(int c) { cellStart[c] = start(c); });
        return true;
    }
    parallelFor(
        backend, "grid.rowStart", rows + 1, SPH_LAMBDA(int r) { rowStart[r] = start(r * nx); });
    parallelFor(
        backend, "grid.cellOffset", rows * (nx + 1), SPH_LAMBDA(int k) {
            const int r = k / (nx + 1), x = k - r * (nx + 1);  // x = nx: the row's count
            const int first = rowStart[r], last = rowStart[r + 1];
            offset[k] =
                static_cast<uint16_t>((x == nx ? last : start.search(r * nx + x, first, last)) - first);
        });
    return false;
}
}  // namespace

// The CPU's stable counting sort, on the thread pool: the particles scattered by bucket (a run of
// cells) from per-chunk histograms, then each bucket counting-sorted by cell on its own. A stable
// sort's result is unique, so order and prefix are those of the one-thread counting sort, bit for
// bit, at any thread count. byBucket: n ints of scratch.
namespace {
void countingSortCpu(const int* keys, int n, int cells, int* order, int* prefix, int* byBucket) {
    int shift = 0;
    while ((static_cast<int64_t>(cells) >> shift) > 4096) ++shift;
    const int buckets = static_cast<int>(((static_cast<int64_t>(cells) - 1) >> shift) + 1);
    const int chunkSize = 16384, chunks = (n + chunkSize - 1) / chunkSize;
    std::vector<int> at(static_cast<size_t>(chunks) * buckets, 0);  // [chunk][bucket]
    auto chunkEnd = [&](int64_t k) { return static_cast<int>(std::min<int64_t>(n, (k + 1) * chunkSize)); };
    ThreadPool& pool = ThreadPool::global();
    auto histogram = [&](int64_t k) {
        int* h = at.data() + k * buckets;
        for (int i = static_cast<int>(k * chunkSize), end = chunkEnd(k); i < end; ++i) ++h[keys[i] >> shift];
    };
    pool.forEach(chunks, 1, histogram);
    // Each (chunk, bucket)'s first place: bucket-major, then by chunk (stability).
    std::vector<int> bucketStart(static_cast<size_t>(buckets) + 1);
    int sum = 0;
    for (int bk = 0; bk < buckets; ++bk) {
        bucketStart[bk] = sum;
        for (int k = 0; k < chunks; ++k) {
            int& a = at[static_cast<size_t>(k) * buckets + bk];
            const int count = a;
            a = sum;
            sum += count;
        }
    }
    bucketStart[buckets] = sum;
    auto scatter = [&](int64_t k) {
        int* a = at.data() + k * buckets;
        for (int i = static_cast<int>(k * chunkSize), end = chunkEnd(k); i < end; ++i)
            byBucket[a[keys[i] >> shift]++] = i;
    };
    pool.forEach(chunks, 1, scatter);
    auto byCell = [&](int64_t bk) {
        const int c0 = static_cast<int>(bk << shift);
        const int c1 = static_cast<int>(std::min<int64_t>(cells, (bk + 1) << shift));
        const int s0 = bucketStart[bk], s1 = bucketStart[bk + 1];
        int* start = prefix + c0;  // the cells' starts, counted first in place
        std::fill(start, start + (c1 - c0), 0);
        for (int k = s0; k < s1; ++k) ++start[keys[byBucket[k]] - c0];
        int run = s0;
        for (int cc = 0; cc < c1 - c0; ++cc) {
            const int count = start[cc];
            start[cc] = run;
            run += count;
        }
        thread_local std::vector<int> cursor;
        cursor.assign(start, start + (c1 - c0));
        for (int k = s0; k < s1; ++k) {
            const int i = byBucket[k];
            order[cursor[keys[i] - c0]++] = i;
        }
    };
    pool.forEach(buckets, 1, byCell);
    prefix[cells] = n;
}
}  // namespace

std::vector<int> NeighborGrid::hostCellStart() const {
    if (m_wide) return m_cellStart.download();
    const std::vector<int> rows = m_rowStart.download();
    const std::vector<uint16_t> offset = m_cellOffset.download();
    const int cells = m_geometry.cellCount(), nx = m_geometry.nx;
    std::vector<int> out(static_cast<size_t>(cells) + 1);
    for (int c = 0; c < cells; ++c) out[c] = rows[c / nx] + offset[c / nx * (nx + 1) + c % nx];
    out[cells] = rows.back();
    return out;
}

void NeighborGrid::build(const Vec4* positions, int n, SortScratch scratch) {
    const int cells = m_geometry.cellCount();
    if (n == 0) {
        // Every cell empty: a zero prefix on the host; on CUDA the binary search of no keys (a
        // host pointer must not reach a kernel).
        const bool host = m_backend == Backend::Cpu;
        const std::vector<int> none(host ? static_cast<size_t>(cells) + 1 : 0, 0);
        m_wide = setCellRanges(m_backend, m_geometry, CellStarts{host ? none.data() : nullptr, nullptr, 0},
                               m_rowStart, m_cellOffset, m_cellStart);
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
    parallelFor(
        m_backend, "grid.keys", n, SPH_LAMBDA(int i) {
            const Vec4 p = positions[i];
            keys[i] = g.cellOf(Vec3{p.x, p.y, p.z});
        });

    if (m_backend == Backend::Cpu) {
        // The cells' starts: host memory for this build only, as the ranges keep their compact form.
        const std::unique_ptr<int[]> prefix(new int[static_cast<size_t>(cells) + 1]);
        countingSortCpu(keys, n, cells, order, prefix.get(), ints(m_sortedKeys, 2));
        m_wide = setCellRanges(m_backend, m_geometry, CellStarts{prefix.get(), nullptr, n}, m_rowStart,
                               m_cellOffset, m_cellStart);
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
    m_wide = setCellRanges(m_backend, m_geometry, CellStarts{nullptr, sortedKeys, n}, m_rowStart,
                           m_cellOffset, m_cellStart);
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
