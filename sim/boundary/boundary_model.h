// The boundary-model interface: the hook points that the four methods of the paper's comparison
// need (docs/method.md, "Boundary models"), so that a model plugs in without touching the solvers.
//
//   kernel terms (inlined into the solver's passes through BoundaryTerms, no virtual calls):
//     density(i, xi, fluidSum, at)        -> rho_i      density pass and PCISPH predicted density
//                                                       (at: the fluid positions xi belongs to)
//     predictedPosition(i, xp)            -> xp'        PCISPH prediction (a wall that holds it)
//     pressureAccel(i, xi, pi, rhoi, dens) -> a_i       inside every pressure-solver iteration
//                                                       (dens: the densities, null = rho0)
//     viscosityAccel(i, xi, vi, rhoi)     -> a_i        with the non-pressure forces
//     addsPressure(), addsViscosity()     (host) false where the term is 0 for every particle:
//                                         its kernel is not launched (an addition of 0 less)
//     wallFreeAtEval(i)                   no term at xEval (the wall selection leaves i out)
//     kWallFreeAtEveryPosition            (constexpr) and none at the PCISPH prediction either:
//                                         the solver then corrects i in the fluid's kernel
//   host hooks (each launches its own passes):
//     prepare(...)      per-particle data of the kernel terms, on the evaluation state
//     restrictMotion(ctx) post-solve restriction (v*, r*) -> (v', r') into ctx.end,
//                       reading the walls at t_n                        Perea-Cordero, Becker
//     afterWallsMoved(ctx) after the walls moved to t_{n+1}: projection, accelerations
//     coupling()        how the wall fields (P', rho') feed the next step's solve
//     metrics           per-step counters, appended to metrics.csv
//
// Adding a model: a Terms struct with the members above, a BoundaryModel subclass, an entry in
// BoundaryTerms, ORILLA_FOR_EACH_BOUNDARY_TERMS and makeBoundaryModel() (boundary_model.cpp). The
// solver passes (sim/solver/) are templates over the Terms type and stay untouched.
//
// Each pass runs the fluid's walk and the model's term as two kernels, the second adding the
// term to what the first stored (the same float operations, so bit-identical to one kernel):
// a term with a walk of its own (Oger's and Perea-Cordero's ghosts, the sample walks) needs up
// to 103 registers and a 480-byte stack, and in one kernel with the fluid walk it set the
// occupancy of every particle's walk (docs/BENCHMARKS.md, "Issue 16's table").
#pragma once

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "sim/boundary/akinci2012.h"
#include "sim/boundary/becker2009.h"
#include "sim/boundary/boundary_set.h"
#include "sim/boundary/oger2006.h"
#include "sim/boundary/perea_cordero.h"
#include "sim/derived_params.h"
#include "sim/fluid.h"
#include "sim/kernel.h"
#include "sim/scene.h"

namespace orilla {

// The kernel terms of every model; the solvers are instantiated once per alternative.
// The ghost models have a second alternative for walls that are container boxes only
// (ghost_fluid.h, WallShapes): the same sums from GPU kernels of half the registers.
using BoundaryTerms = std::variant<Akinci2012Terms, PereaCorderoTerms, PereaCorderoBoxTerms, Oger2006Terms,
                                   Oger2006BoxTerms, Becker2009Terms>;

// X(T) for every alternative of BoundaryTerms: the explicit instantiations of the solver passes
// (sim/solver/*.cpp) are written once with it.
// clang-format off
#define ORILLA_FOR_EACH_BOUNDARY_TERMS(X)                                                          \
    X(Akinci2012Terms) X(PereaCorderoTerms) X(PereaCorderoBoxTerms) X(Oger2006Terms)              \
    X(Oger2006BoxTerms) X(Becker2009Terms)
// clang-format on
#define ORILLA_COUNT_TERMS_(T) +1
static_assert(0 ORILLA_FOR_EACH_BOUNDARY_TERMS(ORILLA_COUNT_TERMS_) == std::variant_size_v<BoundaryTerms>,
              "ORILLA_FOR_EACH_BOUNDARY_TERMS lists every alternative of BoundaryTerms");

// What the host hooks see of a step. For a restricting model integration saves the start state
// into `end` and the simulation swaps end.restrictedPosition / restrictedVelocity in as x / v
// afterwards.
struct StepContext {
    Backend backend;
    // x = r*, v = v* (the free end state), rho and p of the solve; the solve's accelerations and
    // prediction are null (their storage holds `end`).
    FluidView fluid;
    BoundaryView boundary;
    GridView fluidGrid;  // on xEval
    CubicSpline kernel;
    float dt = 0;
    float restDensity = 0;
    Vec3 gravity;
    int dimension = 3;
    RestrictionView end{};  // r^n, v^n in; r', v' out
};

// How a model's per-particle wall fields (FluidView::pWall, rhoWall, written by restrict and
// carried through the sort) enter the next step's pressure solve (method.md, eqs. 20 and 22).
struct WallCoupling {
    bool usesWallFields = false;  // allocate pWall, rhoWall, wallFlags
    PressureConsumer pressure = PressureConsumer::Off;  // boundary.perea_cordero.pressure_restriction
    bool carryDensity = false;    // rho' starts the first PCISPH density evaluation
};

class BoundaryModel {
public:
    virtual ~BoundaryModel() = default;
    virtual const char* name() const = 0;
    // Distance of the samples behind the geometric surface, in units of R_f, when the scene leaves
    // boundary.sample_offset at "auto".
    virtual float defaultSampleOffset(float radiusFactor) const = 0;
    // Distance from a flat sheet of samples at which a resting first fluid layer has rho0 (the
    // initial fill keeps fluid at least this far from the samples). Default: contact, R_f.
    virtual float restDistance(const CubicSpline& kernel, const DerivedParams& derived, float spacing,
                               int dimension) const {
        return derived.particleRadius;
    }
    // Once, after the samples exist (e.g. Akinci's per-sample volumes).
    virtual void initialize(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) = 0;
    // After the boundaries moved at the end of a step (a scene with moving boundaries only):
    // per-sample data that depends on the samples' neighbours (Akinci's volumes).
    virtual void boundaryMoved(Backend, BoundarySet&, const CubicSpline&) {}
    // After the sort, before the solve: per-particle data the kernel terms read (arrays in the
    // sorted order of the evaluation state).
    virtual void prepare(Backend, const FluidView&, const GridView& /*fluidGrid*/, const BoundaryView&) {}
    // The step's wall kernels run over the particles with a wall term only (search.wall_selection,
    // wantsWallSelection in sim/simulation.h): a model's own passes may select likewise.
    void setWallSelection(bool on) { m_selectWalls = on; }
    // The kernel terms the solvers inline into their passes (after prepare).
    virtual BoundaryTerms terms(const BoundaryView& wall, const CubicSpline& kernel) const = 0;
    // Post-solve restriction of (v*, r*): restricts() says whether the model writes v', r'.
    virtual bool restricts() const { return false; }
    virtual void restrictMotion(StepContext&) {}
    virtual void afterWallsMoved(StepContext&) {}
    virtual WallCoupling coupling() const { return {}; }
    virtual std::vector<std::string> metricNames() const { return {}; }
    virtual std::vector<double> metrics() const { return {}; }
    // The wall terms are walks over the ghost fluid (ghost_fluid.h: Oger 2006, Perea-Cordero's
    // ghost readings), which the neighbour list's ghost list replays.
    virtual bool wallTermsAreGhostWalks() const { return false; }

protected:
    bool m_selectWalls = false;
};

// Every wall of the scene is a container box (no obstacle box, no mesh): the ghost models then
// take their ContainerBoxes terms (ghost_fluid.h, WallShapes).
bool wallsAreContainerBoxes(const SceneDesc& scene);
// Every wall is a box, container or obstacle: the surfaces' signed distances are exact (a mesh's
// is a bound away from its surface), so a point at phi from the nearest surface has no point of
// a wall nearer than phi.
bool wallsAreBoxes(const SceneDesc& scene);

// The model named by scene.boundary.method, with the scene's derived values (c0, R_f, the
// integrator's position gain; all but the sample offset and the fill clearance, which depend on
// the model).
std::unique_ptr<BoundaryModel> makeBoundaryModel(const SceneDesc& scene, const DerivedParams& derived);

}  // namespace orilla
