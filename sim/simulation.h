// Simulation: owns the fluid and boundary particles, the neighbour grid, the boundary model and the
// solver state, and advances one time step at a time. No I/O here: the app writes metrics, probes
// and snapshots from what step() leaves behind.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/boundary/boundary_model.h"
#include "sim/boundary/boundary_set.h"
#include "sim/derived_params.h"
#include "sim/fluid.h"
#include "sim/grid.h"
#include "sim/kernel.h"
#include "sim/neighbor_list.h"
#include "sim/scene.h"
#include "sim/solver/pass_context.h"
#include "sim/solver/pressure_solve.h"

namespace orilla {

struct StepStats {
    long step = 0;           // index of the step just taken (1 = the first)
    double time = 0;         // t_{n+1}
    double dt = 0;
    double msStep = 0;       // wall time of the step
    double densityErrorMean = 0;  // mean over particles of max(rho/rho0 - 1, 0)
    double densityErrorMax = 0;   // max of rho/rho0 - 1 (compression)
    // max of max(rho/rho0 - 1, 0) within 2 spacings of a surface, and beyond (the bulk)
    double densityErrorMaxNearWall = 0, densityErrorMaxBulk = 0;
    int iterations = 0;      // pressure-solver iterations (1 for WCSPH)
    bool converged = true;   // PCISPH reached eta within max_iterations
    double kineticEnergy = 0;
    double speedMax = 0;
    double cflMax = 0;       // max |v| dt / h_M
    long penetrating = 0;    // fluid particles with phi < 0 (behind a boundary surface)
    long lost = 0;           // fluid particles outside the domain box
    long overlapping = 0;    // fluid particles with phi < R_f (closer than their radius)
    double firstLayerGap = 0;  // mean phi / R_f of the first layer: 0 <= phi < min phi + R_f
    int rejected = 0;          // attempts of this step rejected (and redone at half the step)
    // PCISPH's predicted density summed over the neighbour list in this step's accepted attempt
    // (search.list_predicted_density; false: it walked the grid)
    bool listPredictedDensity = false;
    std::string rejectReason;  // why the last rejected attempt failed
    std::vector<double> modelMetrics;
};

// Everything a snapshot holds: enough for a bit-identical continuation (arrays in internal order).
struct SimState {
    int dimension = 3;
    long step = 0;
    double time = 0;
    std::vector<Vec4> x, v, a;
    std::vector<float> p;
    std::vector<uint32_t> id;
    // The wall fields of a restricting boundary model (P', rho'), empty for the others: the next
    // step may read them (docs/method.md, Perea-Cordero consumers).
    std::vector<float> pWall, rhoWall;
    float dtScale = 1.f;  // step rejection: the fraction of chooseDt() the next step starts from
    // The rigid state of every boundary (BoundarySet::bodyStates); empty in older snapshots.
    std::vector<BodyState> bodies;
    // A render snapshot (output.snapshot_precision compact or half, sim/state_io.h) holds only
    // what drawing needs; precision says which it was. Its rho is the density of the last step's
    // evaluation (empty in a full snapshot: the next step evaluates it), and a and id are filled
    // in (zero, and the order of the file). setState takes such a state for drawing only.
    SnapshotPrecision precision = SnapshotPrecision::Full;
    std::vector<float> rho;
};

GridGeometry::CellSize cellSizeOf(const SearchParams& search);
GridGeometry::CellSize boundaryCellSizeOf(const SearchParams& search);
// Whether the fluid gets the neighbour list (search.neighbour_list) at `capacity` slots for n
// particles: auto while it takes at most `budget` bytes; `on` throws, naming `source` and the
// parameter, when the slots exceed the list's 32-bit index.
bool wantsNeighbourList(AutoOnOff setting, int n, int capacity, size_t budget, const std::string& source);
// auto's budget for the list: 2 GiB of host memory on the CPU, a quarter of the card's free memory
// on CUDA (docs/BENCHMARKS.md: the list pays 1.2x on the GPU and 1.6x on the CPU).
size_t neighbourListBudget(Backend backend);
// Whether the wall kernels run over the selected wall particles (search.wall_selection). auto: on
// the CPU always; on CUDA when the n particles exceed the threads the card holds at once
// (residentThreads), or when the wall terms are ghost walks with the neighbour list (ghostList:
// the ghost list has rows only in a selection). Otherwise, below that, a kernel over every
// particle is one wave whose time is a wall particle's walk, so the selection only adds its
// launches (H200 and H100, docs/BENCHMARKS.md: 0.86-0.90x at 100k, 1.06-1.59x at 1M and 4M);
// with the ghost list Perea-Cordero's 100k step went 1.35 -> 0.94 ms on an H100.
bool wantsWallSelection(AutoOnOff setting, Backend backend, int n, int residentThreads, bool ghostList);
// The lanes sharing a wall particle's walk (search.wall_lanes, sim/core/lanes.h; `setting` 0 is
// auto). auto: 4 up to kWallLanesUpTo fluid particles, 1 beyond; 2 where the wall terms are ghost
// walks (`ghostWalks`, BoundaryModel::wallTermsAreGhostWalks: the neighbour list's ghost list
// leaves each lane a short read). It depends on n and the model alone, not on the backend, the
// card or the list, so a CPU run and a CUDA run of a scene add the same terms in the same order,
// and the list still gives the walk's sums bit for bit. Measured on an H200 before the ghost list
// (docs/BENCHMARKS.md): 4 lanes 1.07-1.15x at 1M for Perea-Cordero, 1.09x for Oger, 1.02-1.05x
// for Akinci; at 4M, where one thread per wall particle (113k-227k) nearly fills the card already,
// 0.97-1.01x. The threshold lies between the two measured sizes. With the ghost list, on an H100
// at 1M: 2 lanes 1.11x (support 2) and 1.07x (2.4) against 4 for Perea-Cordero, 1.14x and 1.08x
// for Oger; at 4M 1 lane stays the fastest. (Before the ghost list, 2 lanes were 2-4 % slower than
// 4 for Perea-Cordero at 1M and support 2.4 on an H200; a step without the neighbour list walks as
// then, so it likely pays that: not measured.)
constexpr int kWallLanesUpTo = 2000000;
int resolvedWallLanes(int setting, int n, bool ghostWalks);
// Whether the neighbour list stores the gradient factors (search.list_gradients) of a list with
// `capacity` slots a particle. auto: on the CPU always (the step 15-16 % faster at 36 and 75
// slots on the 2-core CPU); on CUDA while the list has at most kStoredGradientSlots slots (an
// H200 at 1M: 4.5 % faster at 36 slots, support 2; 2.4-3.1 % slower at 75, support 2.4, where
// the factors double a 604 B list; docs/BENCHMARKS.md).
constexpr int kStoredGradientSlots = 48;
bool storesListGradients(AutoOnOff setting, Backend backend, int capacity);
// Whether a step's PCISPH predicted density sums over the neighbour list
// (search.list_predicted_density), `motion` being how far the fastest particle of the step's start
// moves within it at its speed (v_max dt; the step's accelerations add dt^2 a, which the rule
// leaves out). The list drops the pairs that enter the support within the step; their relative
// motion is then at most 2 v_max dt, so at motion <= kListPredictedMotion h they enter
// by at most one smoothing length, half the support, where the cubic spline is at most a quarter
// of W(0) and falls as (1 - q)^3. auto: within that bound, which every step of a CFL-limited run
// (time.cfl 0.4: v_max dt <= 0.4 h) keeps; the paper's set-up (fixed dt = 0.025 s) leaves it after
// its first steps (v_max dt reaches 9 h) and walks (docs/method.md, "Neighbour lists").
constexpr float kListPredictedMotion = 0.5f;  // in smoothing lengths
bool usesListPredictedDensity(AutoOnOff setting, float motion, float smoothingLength);
// The fluid particles of the scene's blocks: a lattice at the spacing with each block's velocity,
// in id order (before the wall clearance is applied).
struct FluidSeed {
    Vec4 x, v;
};
std::vector<FluidSeed> initialFluid(const SceneDesc& scene);

// Where the fluid keeps the restriction's start positions (FluidArrays): Lean reads them from
// xEval when the integrator evaluates there (symplectic Euler); SeparateStart always saves a copy,
// as Modak-Sotelino must (a test runs both and compares them bit for bit).
enum class FluidLayout { Lean, SeparateStart };

class Simulation {
public:
    Simulation(const SceneDesc& scene, Backend backend, FluidLayout layout = FluidLayout::Lean);
    ~Simulation();

    // Advances one step. Throws DivergenceError (NaN, escaping particles, runaway speed).
    void step();

    const SceneDesc& scene() const { return m_scene; }
    const DerivedParams& derived() const { return m_derived; }
    const StepStats& stats() const { return m_stats; }
    Backend backend() const { return m_backend; }
    double time() const { return m_time; }
    long stepIndex() const { return m_step; }
    int fluidCount() const { return m_fluid.size(); }
    int boundaryCount() const { return m_boundary.size(); }
    const char* boundaryModelName() const { return m_model->name(); }
    std::vector<std::string> modelMetricNames() const { return m_model->metricNames(); }

    // The state at which the last step evaluated its forces (positions xEval, density, pressure
    // and the grid built on them), labelled with that step's start time. Probes sample it.
    FluidView fluidView() { return m_fluid.view(m_derived.mass); }
    GridView fluidGrid() const { return m_grid.view(m_fluid.xEval.data()); }
    BoundaryView boundaryView() const { return m_boundary.view(); }
    // The boundary model's kernel terms on the evaluation state: the step's (solve() adds its
    // ghost list), and for tests and tools the last step's, whose ghost sums walk.
    BoundaryTerms boundaryTerms() const { return m_model->terms(m_boundary.view(), m_kernel); }
    // The geometric surfaces on the host (probes find wall normals from them).
    std::vector<Surface> hostSurfaces() const { return m_boundary.hostSurfaces(); }
    double evalTime() const { return m_evalTime; }
    // A boundary's rigid velocity from the next step on (BoundarySet::setVelocity), between steps.
    void setBoundaryVelocity(int boundary, Vec3 velocity) { m_boundary.setVelocity(boundary, velocity); }
    // The rigid state of boundary b now (pivot or centre of mass, orientation, velocities).
    BodyState bodyState(int boundary) const { return m_boundary.bodyStates().at(boundary); }
    // The fluid's force and torque on dynamic body b over the last step (docs/bodies.md): the
    // reaction of the wall terms the model applied to the fluid, plus its momentum exchange.
    BodyLoad bodyLoad(int boundary) const;
    const std::vector<int>& dynamicBodies() const { return m_boundary.dynamicBodies(); }
    // Some boundary moves (prescribed or dynamic): its samples change every step.
    bool boundariesMove() const { return m_boundary.moving(); }
    const BodyInertia& bodyInertia(int boundary) const { return m_boundary.inertia(boundary); }
    const CubicSpline& kernel() const { return m_kernel; }

    SimState state() const;
    // Density at the last step's evaluation state, in the order of state().id.
    std::vector<float> density() const { return m_fluid.rho.download(); }
    void setState(const SimState& s);  // throws Error when it does not fit the scene

    // Accumulated wall time per pass [ms] when profiling (synchronises the device per pass).
    void setProfiling(bool on) { m_timer.enable(on); }
    const std::map<std::string, double>& passTimes() const { return m_timer.totals(); }
    // Fluid pairs within the support in the last density pass (bench: interactions/s).
    long long lastPairCount() const { return m_pairCount; }
    // The neighbour list's slots per particle (0: none) and the particles of the last density
    // pass that did not fit (they walked the grid).
    int neighbourListCapacity() const { return m_neighborList.capacity(); }
    int neighbourListOverflow() const { return m_neighborList.overflowing(); }
    // The ghost list's room per lane of a wall particle (0: none; ghost_fluid.h, GhostList) and
    // the lanes of the last solve whose ghosts did not fit (they walked).
    int ghostListSlots() const { return m_ghostList.perStream(); }
    int ghostListOverflow() const {
        return m_selectWalls ? m_ghostList.overflowing(m_wallParticles.count()) : 0;  // its rows
    }
    // The particles the last solve's wall kernels at the evaluation positions ran over (the
    // others have no wall term there: Terms::wallFreeAtEval); 0 when they run over every
    // particle (search.wall_selection).
    int wallParticleCount() const { return m_selectWalls ? m_wallParticles.count() : 0; }
    int wallLanes() const { return m_wallLanes; }  // search.wall_lanes as resolved
    // Bytes on the backend by holder: each fluid array ("fluid.x", ...), the neighbour list, the
    // grid's cells and sort buffers, and the boundary (samples, their grid, the model's arrays).
    // Temporaries of a step (reductions) are not in it: peak minus the sum (orilla bench).
    std::vector<std::pair<std::string, size_t>> memoryBreakdown() const;

    // The parts of step(). Public only because nvcc's extended (__host__ __device__) lambdas
    // may not be defined inside private member functions.
    // Returns false when the step fails a rejection guard (nothing integrated: redo it).
    template <class Terms>
    bool solve(const Terms& terms, float dt, bool guarded);
    float chooseDt() const;
    void sortAndEvaluate(float dt);
    void computeStats(float dt);
    PassContext passContext(float dt);
    template <class Terms>
    GhostListView ghostList(const PassContext& ctx, const Terms& terms, bool atPrediction);
    WallInputs wallInputs(const FluidView& f) const;
    void exchangeRestrictionMomentum(float dt);

private:

    SceneDesc m_scene;
    Backend m_backend;
    DerivedParams m_derived;
    CubicSpline m_kernel;
    FluidArrays m_fluid;
    BoundarySet m_boundary;
    NeighborGrid m_grid;
    NeighborList m_neighborList;  // search.neighbour_list
    GhostList m_ghostList;        // with it, the wall particles' ghosts (ghost models)
    IndexSelection m_wallParticles;  // of each solve: the particles with wall terms at xEval
    bool m_selectWalls = true;
    int m_wallLanes = 1;
    std::unique_ptr<BoundaryModel> m_model;
    StepStats m_stats;
    double m_time = 0, m_evalTime = 0;
    long m_step = 0;
    float m_speedMax = 0;  // of the current velocities (CFL step)
    float m_dtScale = 1;   // step rejection: the step is chooseDt() * m_dtScale
    long long m_pairCount = 0;
    size_t m_boundaryBytes = 0;  // allocated by the boundary set and the model's initialisation
    PassTimer m_timer;
    Buffer<unsigned char> m_statsScratch;  // the end state's reductions (measureEndState)
    // Dynamic bodies: the wall terms' reaction of the accepted solve, and the last step's total.
    std::map<int, BodyLoad> m_solveLoads, m_lastLoads;
};

}  // namespace orilla
