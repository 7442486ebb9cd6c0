// What every pass of a time step sees (sim/solver/*): the backend, the fluid's arrays, the
// neighbour grid on the evaluation state, the kernel and this step's integrator; and the timer
// that accumulates their wall times when profiling. Passes copy what their kernels capture out of
// it (views by value), never the context itself.
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "sim/core/backend.h"
#include "sim/core/memory.h"
#include "sim/core/select.h"
#include "sim/fluid.h"
#include "sim/grid.h"
#include "sim/integrator.h"
#include "sim/kernel.h"
#include "sim/neighbor_list.h"

namespace orilla {

// Accumulated wall time per pass [ms] when on (it synchronises the device after every pass).
class PassTimer {
public:
    explicit PassTimer(Backend backend = Backend::Cpu) : m_backend(backend) {}
    void enable(bool on) { m_on = on; }
    const std::map<std::string, double>& totals() const { return m_totals; }

    template <class F>
    void operator()(const char* pass, F&& f) {
        if (!m_on) return f();
        const auto t0 = std::chrono::steady_clock::now();
        f();
        memory::synchronize(m_backend);
        m_totals[pass] +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }

private:
    Backend m_backend;
    bool m_on = false;
    std::map<std::string, double> m_totals;
};

struct PassContext {
    Backend backend;
    FluidView f;
    GridView grid;  // the fluid's, on f.xEval
    NeighborListView list;  // filled by the density pass (none: every pass walks the grid)
    CubicSpline kernel;
    Integrator integ;  // this step's (dt)
    float restDensity = 0;
    PassTimer* timer = nullptr;
    // The particles whose wall terms at f.xEval may not vanish (Terms::wallFreeAtEval is false):
    // the wall kernels of the passes at xEval run over these only (every particle without an
    // index). The PCISPH predicted density, at other positions, runs over all.
    IndexList wallParticles;
    // The lanes that share a particle's walk in those kernels where the model's terms are walks
    // (search.wall_lanes, sim/core/lanes.h): threads on CUDA, slots of one thread on the CPU.
    int wallLanes = 1;

    // The fluid's own neighbours within the support at f.xEval: the list where the density pass
    // stored them, the grid walk otherwise.
    FluidNeighbors neighbors() const { return FluidNeighbors{grid, list, kernel}; }

    template <class Terms>
    int lanesFor(const Terms& terms) const {
        return terms.sharesWallWalks() ? wallLanes : 1;
    }

    template <class F>
    void timed(const char* pass, F&& f) const {
        (*timer)(pass, static_cast<F&&>(f));
    }
};

}  // namespace orilla
