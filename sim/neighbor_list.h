// The fluid's neighbour list at the evaluation state (search.neighbour_list; docs/method.md,
// "Neighbour search"). A step walks the grid around every particle in up to 8 passes (density,
// non-pressure, the pressure forces of every PCISPH iteration, XSPH), and a walk tests about 4
// candidates per neighbour. The density pass, which walks anyway, records each particle's
// neighbours within the support in the walk's order; the other passes at the same positions and
// radius read them instead of walking. The same j in the same order, the same rij and r2 computed
// the same way: every sum at the evaluation positions is bit-identical with and without the list
// (tests/physics/determinism_test.cpp, NeighbourList.*). PCISPH's predicted density also sums over
// the list (search.list_predicted_density, sim/solver/pcisph.cpp), at the predicted positions:
// there the pairs that enter the support within the step are dropped, as in SPlisHSPlasH.
//
// Each particle has `capacity` slots; one with more neighbours (count > capacity) keeps walking,
// so the list is never wrong, only slower where the fluid is compressed beyond the capacity.
// Layout: row-major on the CPU (a thread reads its particle's row), slot-major on CUDA (a warp
// reads slot k of 32 consecutive particles in one transaction).
#pragma once

#include "sim/core/backend.h"
#include "sim/core/memory.h"
#include "sim/grid.h"
#include "sim/kernel.h"

namespace orilla {

struct NeighborListView {
    int* count = nullptr;  // neighbours of particle i (itself included); > capacity: not stored
    int* index = nullptr;  // null: no list, every pass walks
    // Per slot, the pair's kernel-gradient factor dW/dr / r (<= 0: the kernel falls with r), so
    // that grad W = rij * factor costs no square root, branch or division in the passes that
    // read it; kCoincident where r <= 1e-12, whose gradient is zero (CubicSpline::gradW). Null
    // (search.list_gradients = off): the passes compute the same float from the distance.
    float* gradFactor = nullptr;
    int capacity = 0;
    int rowStride = 0, slotStride = 0;  // slot k of particle i: index[i * rowStride + k * slotStride]
    static constexpr float kCoincident = 1.f;

    SPH_HOST_DEVICE bool stored(int i) const { return index && count[i] <= capacity; }
    // The density pass's recording of particle i's k-th neighbour j at distance r, then its count.
    SPH_HOST_DEVICE void record(int i, int k, int j, float r, const CubicSpline& kernel) const {
        if (!index || k >= capacity) return;
        const int slot = i * rowStride + k * slotStride;
        index[slot] = j;
        if (gradFactor) gradFactor[slot] = r <= 1e-12f ? kCoincident : kernel.dWdr(r) / r;  // as in gradW
    }
    SPH_HOST_DEVICE void finish(int i, int n) const {
        if (index) count[i] = n;
    }
};

// grad_i W of one pair, evaluated when asked for: from the list's factor, or computed.
struct PairGradient {
    const CubicSpline& kernel;
    Vec3 rij;
    float r2;
    float factor;  // the list's (the same float CubicSpline::gradW computes), when listed
    bool listed;
    SPH_HOST_DEVICE Vec3 operator()() const {
        if (listed) return factor > 0.f ? Vec3{} : rij * factor;
        return kernel.gradW(rij, sqrtf(r2));
    }
};

// The fluid's own neighbours at the evaluation state within the support: the list where it holds
// particle i, the grid walk otherwise.
struct FluidNeighbors {
    GridView grid;  // on xEval
    NeighborListView list;
    CubicSpline kernel;  // its support radius is the neighbours' radius

    // f(j, rij = x_i - x_j, r2, gradW) for every j with r2 < r_s^2 at the evaluation positions, in
    // the walk's order, where gradW() is the pair's kernel gradient; xi = grid.positions[i].
    template <class F>
    SPH_HOST_DEVICE void forEachWithGradient(int i, Vec3 xi, F&& f) const {
        if (!list.stored(i))
            return grid.forEachNeighbor(xi, kernel.supportRadius2, [&](int j, Vec3 rij, float r2) {
                f(j, rij, r2, PairGradient{kernel, rij, r2, 0.f, false});
            });
        const int n = list.count[i];
        const int* row = list.index + i * list.rowStride;
        // Two loops, not a test per pair: a branch in the loop cost the H200 0.3 ms of the 1M
        // step's 1.3 ms of pressure passes (docs/BENCHMARKS.md).
        if (list.gradFactor) {
            const float* factors = list.gradFactor + i * list.rowStride;
            for (int k = 0; k < n; ++k) {
                const int j = row[k * list.slotStride];
                const Vec4 q = grid.positions[j];
                const Vec3 rij{xi.x - q.x, xi.y - q.y, xi.z - q.z};
                // r2 < r_s^2: the list holds only those.
                f(j, rij, dot(rij, rij), PairGradient{kernel, rij, 0.f, factors[k * list.slotStride], true});
            }
            return;
        }
        for (int k = 0; k < n; ++k) {
            const int j = row[k * list.slotStride];
            const Vec4 q = grid.positions[j];
            const Vec3 rij{xi.x - q.x, xi.y - q.y, xi.z - q.z};
            const float r2 = dot(rij, rij);
            f(j, rij, r2, PairGradient{kernel, rij, r2, 0.f, false});  // as the walk computes it
        }
    }
    // The same without the gradient: f(j, rij, r2).
    template <class F>
    SPH_HOST_DEVICE void forEach(int i, Vec3 xi, F&& f) const {
        forEachWithGradient(i, xi, [&](int j, Vec3 rij, float r2, const PairGradient&) { f(j, rij, r2); });
    }
};

// Owns the list's storage on the simulation's backend (slots for n particles at a capacity).
class NeighborList {
public:
    NeighborList() = default;
    NeighborList(Backend backend, int n, int capacity, bool storeGradients);
    NeighborListView view() {
        if (m_capacity == 0) return {};
        const bool slotMajor = m_backend == Backend::Cuda;
        return NeighborListView{m_count.data(),
                                m_index.data(),
                                m_gradFactor.size() ? m_gradFactor.data() : nullptr,
                                m_capacity,
                                slotMajor ? 1 : m_capacity,
                                slotMajor ? m_n : 1};
    }
    int capacity() const { return m_capacity; }
    size_t bytes() const {
        return (m_count.size() + m_index.size()) * sizeof(int) + m_gradFactor.size() * sizeof(float);
    }
    // Particles whose neighbours did not fit in the last density pass (they walk).
    int overflowing() const;

private:
    Backend m_backend = Backend::Cpu;
    int m_n = 0, m_capacity = 0;
    Buffer<int> m_count, m_index;
    Buffer<float> m_gradFactor;
};

// The slots a particle gets: `headroom` times the lattice points within the support radius at
// the fluid spacing (itself included), so that a compressed or disordered fluid still fits.
int neighborListCapacity(float supportRadius, float spacing, int dimension, float headroom);

}  // namespace orilla
