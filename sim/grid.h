// Uniform-grid neighbour search: cells over the domain box (of the support radius, half of it —
// the fluid's default — or twice it: GridGeometry::CellSize), particles sorted (stably) by cell, a prefix
// array cellStart (particles of cell c are [cellStart[c], cellStart[c+1])), and the walk over the
// cells within reach (27 cells, 5x5x5 with half-support cells, optionally pruned to the cells the
// support touches, or the 8-cell block). Coordinates outside the domain clamp to the
// border cells: clamping is 1-Lipschitz per axis, so two particles closer than one cell still land
// in the same or adjacent cells and the walk stays exact (escaped particles are counted as lost).
// In 2-D the grid has one cell along y and the walk is the x-z slice of the 3-D one.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/core/lanes.h"
#include "sim/core/memory.h"
#include "sim/core/vec.h"

namespace orilla {

struct GridGeometry {
    Vec3 origin;
    float cellSize = 1, invCellSize = 1;
    int nx = 1, ny = 1, nz = 1;
    int reach = 1;       // cells walked on each side (0: the 8-cell block); cell = support / reach
    bool prune = false;  // forEachNeighbor skips the cells beyond the radius (pruned walk)

    // The three cell sizes of [PC17]'s readings (Perea & Cordero, "An Improved Parallel Technique
    // for Neighbour Search on CUDA", CEIG 2017; docs/method.md, "Neighbour search"):
    //  Support:       cells of the support radius, the classic 27-cell walk;
    //  HalfSupport:   cells of half of it, a 5x5x5 walk over 42 % less volume (the pruning trims
    //                 it to about a third of the 27-cell candidates);
    //  DoubleSupport: cells of twice the support, the 2x2x2 block on the particle's nearer side
    //                 of its cell (8 cells, 64 r_s^3 scanned).
    enum class CellSize { Support, HalfSupport, DoubleSupport };

    // Cells cover [lo, hi] with one spare cell on every side.
    static GridGeometry make(Vec3 lo, Vec3 hi, float supportRadius, int dimension,
                             CellSize cells = CellSize::Support);
    int cellCount() const { return nx * ny * nz; }

    SPH_HOST_DEVICE int coord(float v, float o, int n) const {
        return clampInt(static_cast<int>(floorf((v - o) * invCellSize)), 0, n - 1);
    }
    // The two cells of the 8-cell block along one axis (a particle beyond the domain keeps its
    // border cell and the one inside).
    SPH_HOST_DEVICE void blockRange(float v, float o, int c, int n, int& lo, int& hi) const {
        const float frac = (v - o) * invCellSize - c;  // position inside its cell, in cells
        const int other = frac < 0.5f ? c - 1 : c + 1;
        lo = c < other ? c : other;
        hi = c < other ? other : c;
        if (lo < 0) lo = 0;
        if (hi > n - 1) hi = n - 1;
    }
    SPH_HOST_DEVICE int cellOf(Vec3 p) const {
        const int cx = coord(p.x, origin.x, nx), cy = coord(p.y, origin.y, ny),
                  cz = coord(p.z, origin.z, nz);
        return (cz * ny + cy) * nx + cx;
    }
};

// What a kernel needs to walk the cells: geometry, the cells' particle ranges and the sorted
// positions. The ranges are compact: the first particle of every x-row (rowStart, 4 bytes a row)
// and each cell's offset from it (cellOffset, 2 bytes a cell, and the row's count after its last
// cell, so that a row's range takes one start and two offsets) — half the bytes of a 32-bit prefix
// over every cell, most of which a tank leaves empty (docs/BENCHMARKS.md, "Memory"). A build in
// which some row holds more than 65535 particles (escaped particles clamp into the border rows)
// keeps the 32-bit prefix instead (cellStart, null otherwise).
struct GridView {
    GridGeometry geometry;
    const int* rowStart = nullptr;         // ny nz + 1 entries (the last: n)
    const uint16_t* cellOffset = nullptr;  // nx + 1 a row: its cells' starts, then its count
    const int* cellStart = nullptr;        // cellCount() + 1 entries, only when a row overflows
    const Vec4* positions = nullptr;

    static constexpr int kMaxRowParticles = 65535;

    // [begin, end): the particles of cells a..b of x-row r (the cells of a row are adjacent in
    // the sorted order): the row's start and two of its offsets.
    SPH_HOST_DEVICE void rowRange(int r, int a, int b, int& begin, int& end) const {
        if (cellStart) {
            const int row = r * geometry.nx;
            begin = cellStart[row + a];
            end = cellStart[row + b + 1];
            return;
        }
        const int first = rowStart[r];
        const uint16_t* offset = cellOffset + r * (geometry.nx + 1);
        begin = first + offset[a];
        end = first + offset[b + 1];
    }

    // Distance from v to cell c along one axis (border cells are unbounded: they hold the
    // clamped particles of everything beyond the domain).
    SPH_HOST_DEVICE static float axisGap(float v, float origin, float size, int c, int n) {
        const float lo = origin + c * size, hi = lo + size;
        if (c > 0 && v < lo) return lo - v;
        if (c < n - 1 && v > hi) return v - hi;
        return 0.f;
    }

    // Calls visit(begin, end) for the index ranges of the cells overlapping the box [lo, hi], a
    // row at a time: every point of the box lies in one of them. For walks whose reach is not the
    // geometry's (Perea-Cordero's Algorithm 3, Akinci's clearance).
    template <class F>
    SPH_HOST_DEVICE void forEachRangeInBox(Vec3 lo, Vec3 hi, F&& visit) const {
        const GridGeometry& g = geometry;
        const int x0 = g.coord(lo.x, g.origin.x, g.nx), x1 = g.coord(hi.x, g.origin.x, g.nx);
        const int y0 = g.coord(lo.y, g.origin.y, g.ny), y1 = g.coord(hi.y, g.origin.y, g.ny);
        const int z0 = g.coord(lo.z, g.origin.z, g.nz), z1 = g.coord(hi.z, g.origin.z, g.nz);
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y) {
                int begin, end;
                rowRange(z * g.ny + y, x0, x1, begin, end);
                visit(begin, end);
            }
    }

    // Calls visit(begin, end) for the contiguous index ranges of the cells around p: the cells of
    // an x-row are adjacent in the sorted order, so a row is one range. With pruneRadius2 > 0
    // (the pruned walk of [PC17], docs/method.md, "Neighbour search") a row whose nearest point is
    // at least that far from p is skipped and the others are trimmed to the cells that the
    // sphere's chord through the row reaches — exact for neighbours of p itself within that
    // radius (grown by a hair against rounding).
    template <class F>
    SPH_HOST_DEVICE void forEachCandidateRange(Vec3 p, F&& visit, float pruneRadius2 = -1.f) const {
        const GridGeometry& g = geometry;
        const int cx = g.coord(p.x, g.origin.x, g.nx), cy = g.coord(p.y, g.origin.y, g.ny),
                  cz = g.coord(p.z, g.origin.z, g.nz);
        int x0, x1, y0, y1, z0, z1;
        if (g.reach == 0) {
            // 8-cell block: per axis the particle's cell and the neighbour on its nearer side
            // (every point within half a cell = one support of p lies in those two).
            g.blockRange(p.x, g.origin.x, cx, g.nx, x0, x1);
            g.blockRange(p.y, g.origin.y, cy, g.ny, y0, y1);
            g.blockRange(p.z, g.origin.z, cz, g.nz, z0, z1);
        } else {
            const int r = g.reach;
            x0 = cx - r > 0 ? cx - r : 0, x1 = cx + r < g.nx - 1 ? cx + r : g.nx - 1;
            y0 = cy - r > 0 ? cy - r : 0, y1 = cy + r < g.ny - 1 ? cy + r : g.ny - 1;
            z0 = cz - r > 0 ? cz - r : 0, z1 = cz + r < g.nz - 1 ? cz + r : g.nz - 1;
        }
        const bool prune = pruneRadius2 > 0.f;
        const float limit = pruneRadius2 * 1.0002f + 1e-12f;
        // Squared gaps of the walked rows along y (at most 2 reach + 1 of them).
        float gy2[5] = {0, 0, 0, 0, 0};
        if (prune)
            for (int y = y0; y <= y1; ++y) {
                const float gy = axisGap(p.y, g.origin.y, g.cellSize, y, g.ny);
                gy2[y - y0] = gy * gy;
            }
        for (int z = z0; z <= z1; ++z) {
            float gz2 = 0.f;
            if (prune) {
                const float gz = axisGap(p.z, g.origin.z, g.cellSize, z, g.nz);
                gz2 = gz * gz;
                if (gz2 >= limit) continue;
            }
            for (int y = y0; y <= y1; ++y) {
                int a = x0, b = x1;
                if (prune) {
                    const float d2 = gy2[y - y0] + gz2;
                    if (d2 >= limit) continue;
                    const float chord = sqrtf(limit - d2);
                    const int ca = g.coord(p.x - chord, g.origin.x, g.nx);
                    const int cb = g.coord(p.x + chord, g.origin.x, g.nx);
                    if (ca > a) a = ca;
                    if (cb < b) b = cb;
                }
                int begin, end;
                rowRange(z * g.ny + y, a, b, begin, end);
                visit(begin, end);
            }
        }
    }

    // Calls f(j, rij = p - x_j, r2) for every j with r2 < radius2. `at` is the array the distances
    // are taken to (the sorted positions, or a predicted copy in the same order).
    template <class F>
    SPH_HOST_DEVICE void forEachNeighbor(Vec3 p, float radius2, const Vec4* at, F&& f) const {
        forEachCandidateRange(
            p,
            [&](int begin, int end) {
                for (int j = begin; j < end; ++j) {
                    const Vec4 q = at[j];
                    const Vec3 rij{p.x - q.x, p.y - q.y, p.z - q.z};
                    const float r2 = dot(rij, rij);
                    if (r2 < radius2) f(j, rij, r2);
                }
            },
            geometry.prune ? radius2 : -1.f);
    }
    template <class F>
    SPH_HOST_DEVICE void forEachNeighbor(Vec3 p, float radius2, F&& f) const {
        forEachNeighbor(p, radius2, positions, f);
    }
    // The same walk over the grid's positions shared by lanes (lanes.h): f(j, rij, r2, slot).
    template <class F>
    SPH_HOST_DEVICE void forEachNeighborOnLanes(Vec3 p, float radius2, Lanes lanes, F&& f) const {
        forEachCandidateRange(
            p,
            [&](int begin, int end) {
                for (int j = lanes.first(begin); j < end; j += lanes.step()) {
                    const Vec4 q = positions[j];
                    const Vec3 rij{p.x - q.x, p.y - q.y, p.z - q.z};
                    const float r2 = dot(rij, rij);
                    if (r2 < radius2) f(j, rij, r2, lanes.slot(j, begin));
                }
            },
            geometry.prune ? radius2 : -1.f);
    }
};

// Memory a caller lends one build of the sort instead of the grid's own buffers: `ints` holds 4 n
// ints (the keys, the permutation, and on CUDA the sorted keys and the identity), `temp` the radix
// sort's scratch (tempBytes of it; a larger need falls back to the grid's own buffer). The fluid
// lends its solve arrays, free at the sort (FluidArrays::sortScratch): one set of sort buffers.
struct SortScratch {
    int* ints = nullptr;
    void* temp = nullptr;
    size_t tempBytes = 0;
};

// Owns the sort: keys, the permutation and the cell ranges, on the simulation's backend.
class NeighborGrid {
public:
    NeighborGrid() = default;
    NeighborGrid(Backend backend, const GridGeometry& geometry);

    // Sorts `positions` (n entries) by cell, stably: order()[i] is the old index of the particle
    // that goes to place i. The caller gathers its arrays with it (gather() below). With lent
    // scratch, order() lives there and is valid until the lender reuses it.
    void build(const Vec4* positions, int n, SortScratch scratch = {});
    // Frees the sort's own buffers (a static set of samples, sorted once, keeps its cell ranges).
    void releaseSortBuffers();

    const int* order() const { return m_orderPtr; }
    // The first particle of every cell (cellCount() + 1 entries), on the host, from either form.
    std::vector<int> hostCellStart() const;
    // The last build kept the 32-bit prefix (a row held more than 65535 particles).
    bool wide() const { return m_wide; }
    const GridGeometry& geometry() const { return m_geometry; }
    GridView view(const Vec4* sortedPositions) const {
        if (m_wide) return GridView{m_geometry, nullptr, nullptr, m_cellStart.data(), sortedPositions};
        return GridView{m_geometry, m_rowStart.data(), m_cellOffset.data(), nullptr, sortedPositions};
    }
    Backend backend() const { return m_backend; }
    // Bytes held: the cell ranges, and the sort's keys, permutation and scratch.
    size_t cellBytes() const {
        return (m_rowStart.size() + m_cellStart.size()) * sizeof(int) +
               m_cellOffset.size() * sizeof(uint16_t);
    }
    size_t sortBytes() const {
        return (m_keys.size() + m_order.size() + m_sortedKeys.size() + m_iota.size()) * sizeof(int) +
               m_sortTemp.size();
    }

private:
    Backend m_backend = Backend::Cpu;
    GridGeometry m_geometry;
    Buffer<int> m_rowStart, m_cellStart, m_keys, m_order, m_sortedKeys, m_iota;
    Buffer<uint16_t> m_cellOffset;
    Buffer<unsigned char> m_sortTemp;
    const int* m_orderPtr = nullptr;  // m_order, or the lent scratch's
    bool m_wide = false;
};

// dst[i] = src[order[i]] for i < n.
template <class T>
void gather(Backend backend, const int* order, const T* src, T* dst, int n);

}  // namespace orilla
