// Fluid particles as a structure of arrays, in cell-sorted order. FluidArrays owns the buffers on
// the simulation's backend; FluidView is the trivially copyable set of raw pointers kernels capture
// by value. Positions are Vec4 so that the array can be bound as a GL vertex buffer.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "sim/core/memory.h"
#include "sim/core/vec.h"
#include "sim/grid.h"

namespace orilla {

struct FluidView {
    int n = 0;
    float mass = 0;
    // State at t_n (persistent; reordered by every sort).
    Vec4* x = nullptr;   // position
    Vec4* v = nullptr;   // velocity
    Vec4* a = nullptr;   // acceleration of the last step (null unless kept: output.acceleration)
    float* p = nullptr;  // pressure of the last solve (a boundary model may seed the next one)
    uint32_t* id = nullptr;  // stable particle id (outputs are written in id order)
    // Per-step arrays of the solve (not reordered). After integration aOther, aPressure and xPred
    // are free and hold the restriction's arrays instead (RestrictionView): the end-of-step view
    // (FluidArrays::endOfStepView) has them null, so that nothing reads them by their old name.
    Vec4* xEval = nullptr;   // positions where forces are evaluated (= x for symplectic Euler)
    Vec4* aOther = nullptr;  // non-pressure acceleration (gravity, viscosity)
    Vec4* aPressure = nullptr;  // pressure acceleration of the solve
    Vec4* xPred = nullptr;   // PCISPH predicted end positions
    float* rho = nullptr;    // density at xEval
    float* rhoPred = nullptr;  // PCISPH predicted density
    int* neighbours = nullptr;  // fluid neighbours within the support (density pass)
    // The pressure forces' j-term p_j / rho_j^2, once per particle (computePressureForces), in
    // swap1's storage: free during the solve (the sort and the end-state stats use it).
    float* pressureTerm = nullptr;
    // Wall fields of a restricting boundary model (null otherwise): P' (eq. 20) and rho' (eq. 22)
    // of the last step, < 0 where none (reordered by every sort: the next solve may read them),
    // and the per-particle outcome flags of the last restriction (WallFlag).
    float* pWall = nullptr;
    float* rhoWall = nullptr;
    uint32_t* wallFlags = nullptr;

    // The last step's acceleration, or zero where it is not kept (symplectic Euler never needs
    // it: Integrator::evalPosition and evalVelocity ignore it).
    SPH_HOST_DEVICE Vec3 lastAcceleration(int i) const { return a ? xyz(a[i]) : Vec3{}; }
};

// What a restricting boundary model reads and writes after the solve (docs/method.md, "Time
// step"): the start state that integration saves, and the restricted end state the model writes,
// which the simulation then swaps in as x and v. The four arrays reuse storage of the solve that
// is free once integration has read it (FluidArrays::restrictionView says which, in one place).
struct RestrictionView {
    Vec4* startPosition = nullptr;       // r^n (saved by integration)
    Vec4* startVelocity = nullptr;       // v^n (saved by integration)
    Vec4* restrictedPosition = nullptr;  // r', becomes x
    Vec4* restrictedVelocity = nullptr;  // v', becomes v
};

// The bits of FluidView::wallFlags that any reader may rely on (the renderer's "boundary" colour):
// the wall restricted the particle's motion in the last step. A model's other bits are its own
// (Perea-Cordero's WallFlag).
constexpr uint32_t kWallRestricted = 3u;

// Storage is reused wherever a pass leaves an array free (docs/BENCHMARKS.md, "Memory"): the
// sort's keys, permutation and radix scratch live in the solve's aPressure and aOther, its
// gathers go through xPred; with symplectic Euler the restriction reads r^n from xEval and the
// passes after integration write into xPred, so only Modak-Sotelino has a spare array (swap4).
class FluidArrays {
public:
    // separateEvalPositions: the integrator evaluates the forces away from the start positions
    // (Modak-Sotelino), so the restriction needs its own copy of r^n. keepAcceleration: the
    // last step's acceleration a (Modak-Sotelino's predictor, the snapshots and the exports).
    void allocate(Backend b, int n, bool separateEvalPositions, bool keepAcceleration) {
        m_n = n;
        for (Buffer<Vec4>* buf : {&x, &v, &xEval, &aOther, &aPressure, &xPred}) {
            buf->setBackend(b);
            buf->resize(n);
        }
        a.setBackend(b);
        a.resize(keepAcceleration ? n : 0);
        swap4.setBackend(b);
        swap4.resize(separateEvalPositions ? n : 0);
        for (Buffer<float>* buf : {&p, &rho, &rhoPred, &swap1}) {
            buf->setBackend(b);
            buf->resize(n);
        }
        id.setBackend(b);
        id.resize(n);
        neighbours.setBackend(b);
        neighbours.resize(n);
    }
    // The wall fields (FluidView::pWall, rhoWall, wallFlags), for models that write them.
    void allocateWallFields(Backend b) {
        for (Buffer<float>* buf : {&pWall, &rhoWall}) {
            buf->setBackend(b);
            buf->upload(std::vector<float>(static_cast<size_t>(m_n), -1.f));
        }
        wallFlags.setBackend(b);
        wallFlags.resize(m_n);
        wallFlags.zero();
    }
    // Bytes per array, by the FluidView names (the memory breakdown of `orilla bench`).
    std::vector<std::pair<const char*, size_t>> bytesByArray() const {
        std::vector<std::pair<const char*, size_t>> out;
        auto add = [&](const char* name, const auto& b) {
            if (b.size()) out.emplace_back(name, b.size() * sizeof(*b.data()));
        };
        add("x", x), add("v", v), add("a", a), add("xEval", xEval), add("aOther", aOther);
        add("aPressure", aPressure), add("xPred", xPred), add("swap4", swap4), add("p", p);
        add("rho", rho), add("rhoPred", rhoPred), add("swap1", swap1), add("id", id);
        add("neighbours", neighbours), add("pWall", pWall);
        add("rhoWall", rhoWall), add("wallFlags", wallFlags);
        return out;
    }
    bool hasWallFields() const { return pWall.size() == static_cast<size_t>(m_n) && m_n > 0; }
    int size() const { return m_n; }

    FluidView view(float mass) {
        FluidView f;
        f.n = m_n;
        f.mass = mass;
        f.x = x.data();
        f.v = v.data();
        f.a = a.size() ? a.data() : nullptr;
        f.p = p.data();
        f.id = id.data();
        f.xEval = xEval.data();
        f.aOther = aOther.data();
        f.aPressure = aPressure.data();
        f.xPred = xPred.data();
        f.rho = rho.data();
        f.rhoPred = rhoPred.data();
        f.neighbours = neighbours.data();
        f.pressureTerm = swap1.data();
        if (hasWallFields()) {
            f.pWall = pWall.data();
            f.rhoWall = rhoWall.data();
            f.wallFlags = wallFlags.data();
        }
        return f;
    }
    // The view of the end of a step, once integration has run: the solve's arrays that the
    // restriction reuses are null (their content is gone).
    FluidView endOfStepView(float mass) {
        FluidView f = view(mass);
        f.aOther = f.aPressure = f.xPred = nullptr;
        f.pressureTerm = nullptr;
        return f;
    }
    // What the sort may use at the start of a step, before the solve writes its arrays: the
    // grid's ints in aPressure (4 n ints fill its n Vec4), the radix scratch in aOther.
    SortScratch sortScratch() {
        return SortScratch{reinterpret_cast<int*>(aPressure.data()), aOther.data(),
                           aOther.size() * sizeof(Vec4)};
    }
    // The target of the sort's gathers (free then: the sort's own arrays are elsewhere).
    Buffer<Vec4>& sortTarget() { return xPred; }
    // The out-of-place target of the passes after integration (XSPH, the restricted velocity):
    // free once integration has read the PCISPH prediction, unless the restriction keeps r^n there.
    Buffer<Vec4>& spareAfterIntegration() { return swap4.size() ? swap4 : xPred; }
    // Where the restriction's arrays live: storage of the solve that integration has read (the
    // non-pressure and pressure accelerations, the PCISPH prediction) and the spare target. With
    // symplectic Euler r^n is xEval itself (forces are evaluated at the start positions), which
    // integration then leaves as it is; Modak-Sotelino saves it in xPred.
    RestrictionView restrictionView() {
        Vec4* start = swap4.size() ? xPred.data() : xEval.data();
        return RestrictionView{start, aPressure.data(), aOther.data(), spareAfterIntegration().data()};
    }
    // x <- r', v <- v' (the storage of restrictionView().restricted*).
    void acceptRestricted() {
        x.swap(aOther);
        v.swap(spareAfterIntegration());
    }

    Buffer<Vec4> x, v, a, xEval, aOther, aPressure, xPred;
    Buffer<float> p, rho, rhoPred;
    Buffer<uint32_t> id;
    Buffer<int> neighbours;
    Buffer<float> pWall, rhoWall;
    Buffer<uint32_t> wallFlags;
    // Out-of-place targets, swapped in after the pass: Modak-Sotelino's XSPH velocity and
    // restricted velocity (swap4, empty with symplectic Euler), the sort's scalar gathers and the
    // stats' per-particle phi (swap1, free between sorts).
    Buffer<Vec4> swap4;
    Buffer<float> swap1;

private:
    int m_n = 0;
};

}  // namespace orilla
