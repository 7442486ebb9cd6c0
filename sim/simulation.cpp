// One time step (docs/method.md, "Time step"): predicted evaluation state -> neighbour search ->
// density -> non-pressure forces -> pressure solve (WCSPH or PCISPH) -> integration -> the boundary
// model's restriction and seed -> statistics. Every pass is a parallelFor over one kernel source.
#include "sim/simulation.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/mesh/mesh_boundary.h"
#include "sim/scene_loader.h"
#include "sim/solver/density.h"
#include "sim/solver/forces.h"
#include "sim/solver/integration.h"
#include "sim/solver/pcisph.h"
#include "sim/solver/statistics.h"
#include "sim/solver/wcsph.h"

namespace orilla {

// ---------------------------------------------------------------------------------------------
// [SECTION] initial state

namespace {
GridGeometry::CellSize cellSizeOr(SearchCellSize s, GridGeometry::CellSize automatic) {
    switch (s) {
        case SearchCellSize::Support: return GridGeometry::CellSize::Support;
        case SearchCellSize::DoubleSupport: return GridGeometry::CellSize::DoubleSupport;
        case SearchCellSize::HalfSupport: return GridGeometry::CellSize::HalfSupport;
        case SearchCellSize::Auto: break;
    }
    return automatic;
}
}  // namespace

// auto: the fastest measured — half-support cells on the 2-core CPU and on the H100 (1M
// particles: 2.95 against 3.85 ms/step for the 27-cell walk, docs/BENCHMARKS.md).
GridGeometry::CellSize cellSizeOf(const SearchParams& s) {
    return cellSizeOr(s.cellSize, GridGeometry::CellSize::HalfSupport);
}

// auto: cells of the support. The samples lie on surfaces, so nearly all of their cells are empty:
// the table of their cell ranges takes an eighth of the half-support one's memory, and on an H100
// the wall kernels ran faster over 27 larger cells than over 125 (the 1M dam break's late step
// 4 %). Another cell size walks the samples in another order: the same terms to rounding
// (docs/BENCHMARKS.md, "The boundary's own cells").
GridGeometry::CellSize boundaryCellSizeOf(const SearchParams& s) {
    return cellSizeOr(s.boundaryCellSize, GridGeometry::CellSize::Support);
}

size_t neighbourListBudget(Backend backend) {
    // The card's free memory when the simulation is built: a second simulation on the card (the
    // renderer's evaluation, an interactive reset) sees what the first one took.
    return backend == Backend::Cuda ? cudaFreeMemoryBytes() / 4 : size_t(2) << 30;
}

bool storesListGradients(AutoOnOff setting, Backend backend, int capacity) {
    if (setting != AutoOnOff::Auto) return setting == AutoOnOff::On;
    return backend == Backend::Cpu || capacity <= kStoredGradientSlots;
}

bool usesListPredictedDensity(AutoOnOff setting, float motion, float smoothingLength) {
    if (setting != AutoOnOff::Auto) return setting == AutoOnOff::On;
    return motion <= kListPredictedMotion * smoothingLength;
}

bool wantsWallSelection(AutoOnOff setting, Backend backend, int n, int residentThreads, bool ghostList) {
    if (setting != AutoOnOff::Auto) return setting == AutoOnOff::On;
    return backend == Backend::Cpu || n > residentThreads || ghostList;
}

int resolvedWallLanes(int setting, int n, bool ghostWalks) {
    if (setting > 0) return setting;
    if (n > kWallLanesUpTo) return 1;
    return ghostWalks ? 2 : 4;
}

bool wantsNeighbourList(AutoOnOff setting, int n, int capacity, size_t budget, const std::string& source) {
    if (setting == AutoOnOff::Off) return false;
    // The list indexes its slots with 32-bit ints. auto also keeps it within the budget (8 bytes
    // a slot), so that a large run does not run out of memory for a speed-up; `on` asks for it
    // whatever it costs.
    const double slots = double(n) * capacity;
    if (slots >= 2147483647.0) {
        if (setting == AutoOnOff::Auto) return false;
        throw Error(source + ": search.neighbour_list: " + std::to_string(n) + " particles x " +
                    std::to_string(capacity) +
                    " slots exceed the list's 32-bit index; set it to off or auto");
    }
    return setting == AutoOnOff::On || slots * 8.0 <= double(budget);
}

std::vector<FluidSeed> initialFluid(const SceneDesc& s) {
    const float sp = s.fluid.spacing;
    std::vector<FluidSeed> out;
    auto count = [&](float a, float b) {
        return std::max(0, static_cast<int>(std::floor((b - a) / sp + 1e-3f)));
    };
    for (const auto& b : s.fluidBlocks) {
        if (!b.mesh.empty()) {  // a closed mesh filled on the same lattice (sim/mesh/mesh_boundary.h)
            for (const Vec3& p : mesh::fillMesh(b, sp, s.dimension))
                out.push_back(FluidSeed{toVec4(p), toVec4(b.velocity)});
            continue;
        }
        const int nx = count(b.box.min.x, b.box.max.x), nz = count(b.box.min.z, b.box.max.z);
        const int ny = s.dimension == 3 ? count(b.box.min.y, b.box.max.y) : 1;
        const Vec3 v = s.dimension == 3 ? b.velocity : Vec3{b.velocity.x, 0.f, b.velocity.z};
        for (int iz = 0; iz < nz; ++iz)
            for (int iy = 0; iy < ny; ++iy)
                for (int ix = 0; ix < nx; ++ix) {
                    const Vec3 p{b.box.min.x + (ix + 0.5f) * sp,
                                 s.dimension == 3 ? b.box.min.y + (iy + 0.5f) * sp : 0.f,
                                 b.box.min.z + (iz + 0.5f) * sp};
                    out.push_back(FluidSeed{toVec4(p), toVec4(v)});
                }
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] construction and state

Simulation::Simulation(const SceneDesc& scene, Backend backend, FluidLayout layout)
    : m_scene(scene), m_backend(backend), m_ghostList(backend), m_wallParticles(backend), m_timer(backend) {
    checkScene(scene);
    // c0 does not depend on where the samples lie; the model then says where they do, unless
    // the scene does.
    m_derived = deriveParams(scene);
    m_model = makeBoundaryModel(scene, m_derived);
    const float offsetRf = scene.boundary.sampleOffset
                               ? *scene.boundary.sampleOffset
                               : m_model->defaultSampleOffset(scene.boundary.radiusFactor);
    m_derived.boundarySampleOffset = offsetRf * m_derived.particleRadius;
    m_kernel = CubicSpline::make(m_derived.supportRadius, scene.dimension);

    // The fluid's grid and the boundary samples' own, over the same domain.
    const auto gridOver = [&](GridGeometry::CellSize cells) {
        const Box& dom = m_derived.domain;
        GridGeometry g = GridGeometry::make(dom.min, dom.max, m_derived.supportRadius, scene.dimension, cells);
        g.prune = scene.search.prune;
        return g;
    };
    m_grid = NeighborGrid(backend, gridOver(cellSizeOf(scene.search)));
    const size_t before = memory::currentBytes(backend);
    m_boundary.build(scene, backend, gridOver(boundaryCellSizeOf(scene.search)), m_derived.boundarySpacing,
                     m_derived.boundarySampleOffset);
    m_model->initialize(backend, m_boundary, m_kernel);
    m_boundaryBytes = memory::currentBytes(backend) - before;

    // Fluid lattice; particles closer to a wall than the model's rest distance (at least R_f)
    // are not created: a first layer squeezed against the wall starts the run with an explosion.
    m_derived.fillClearance =
        std::max(m_derived.particleRadius,
                 m_model->restDistance(m_kernel, m_derived, scene.fluid.spacing, scene.dimension) -
                     m_derived.boundarySampleOffset);
    const std::vector<Surface> surfaces = m_boundary.hostSurfaces();
    const SurfaceList list{surfaces.data(), static_cast<int>(surfaces.size())};
    const float keepFrom = m_derived.fillClearance - 0.01f * scene.fluid.spacing;
    std::vector<Vec4> x, v;
    for (const FluidSeed& seed : initialFluid(scene)) {
        if (list.count && list.signedDistance(xyz(seed.x)) < keepFrom) continue;
        x.push_back(seed.x);
        v.push_back(seed.v);
    }
    if (x.empty())
        throw Error(scene.sourcePath + ": /fluid_blocks: no fluid particle lies inside the "
                                       "boundaries, clear of the walls");
    const int n = static_cast<int>(x.size());
    const bool modakSotelino = scene.integrator.type == IntegratorType::ModakSotelino;
    m_fluid.allocate(backend, n, layout == FluidLayout::SeparateStart || modakSotelino,
                     modakSotelino || scene.output.acceleration);
    if (m_model->coupling().usesWallFields) m_fluid.allocateWallFields(backend);
    m_fluid.x.upload(x);
    m_fluid.v.upload(v);
    m_fluid.a.zero();
    m_fluid.p.zero();
    std::vector<uint32_t> ids(n);
    for (int i = 0; i < n; ++i) ids[i] = static_cast<uint32_t>(i);
    m_fluid.id.upload(ids);
    m_fluid.rho.zero();
    m_fluid.neighbours.zero();
    m_fluid.xEval.copyFrom(m_fluid.x);
    const int capacity = neighborListCapacity(m_derived.supportRadius, scene.fluid.spacing, scene.dimension,
                                              scene.search.listHeadroom);
    if (wantsNeighbourList(scene.search.neighbourList, n, capacity, neighbourListBudget(backend),
                           scene.sourcePath))
        m_neighborList = NeighborList(backend, n, capacity,
                                      storesListGradients(scene.search.listGradients, backend, capacity));
    const bool ghostList = m_neighborList.capacity() > 0 && m_model->wallTermsAreGhostWalks();
    m_selectWalls = wantsWallSelection(scene.search.wallSelection, backend, n,
                                       backend == Backend::Cuda ? cudaResidentThreads() : 0, ghostList);
    m_model->setWallSelection(m_selectWalls);
    m_wallLanes = resolvedWallLanes(scene.search.wallLanes, n, m_model->wallTermsAreGhostWalks());

    float vmax = 0;
    for (const auto& vi : v) vmax = std::max(vmax, length(xyz(vi)));
    m_speedMax = vmax;
    m_stats.modelMetrics.assign(m_model->metricNames().size(), 0.0);
    m_statsScratch.setBackend(backend);
    m_statsScratch.resize(kEndStateScratchBytes);
    m_statsScratch.zero();
}

Simulation::~Simulation() = default;

std::vector<std::pair<std::string, size_t>> Simulation::memoryBreakdown() const {
    std::vector<std::pair<std::string, size_t>> out;
    for (const auto& [name, bytes] : m_fluid.bytesByArray())
        out.emplace_back(std::string("fluid.") + name, bytes);
    if (m_neighborList.bytes()) out.emplace_back("neighbour_list", m_neighborList.bytes());
    if (m_ghostList.bytes()) out.emplace_back("ghost_list", m_ghostList.bytes());
    if (m_wallParticles.bytes()) out.emplace_back("wall_particles", m_wallParticles.bytes());
    out.emplace_back("grid.cells", m_grid.cellBytes());
    out.emplace_back("grid.sort", m_grid.sortBytes());
    out.emplace_back("boundary", m_boundaryBytes);
    return out;
}

SimState Simulation::state() const {
    SimState s;
    s.dimension = m_scene.dimension;
    s.step = m_step;
    s.time = m_time;
    s.x = m_fluid.x.download();
    s.v = m_fluid.v.download();
    s.a = m_fluid.a.download();
    s.p = m_fluid.p.download();
    s.id = m_fluid.id.download();
    if (m_fluid.hasWallFields()) {
        s.pWall = m_fluid.pWall.download();
        s.rhoWall = m_fluid.rhoWall.download();
    }
    s.dtScale = m_dtScale;
    if (m_boundary.moving()) s.bodies = m_boundary.bodyStates();  // a static scene: none
    return s;
}

void Simulation::setState(const SimState& s) {
    const size_t n = static_cast<size_t>(fluidCount());
    if (s.dimension != m_scene.dimension)
        throw Error("snapshot: dimension " + std::to_string(s.dimension) + " does not match the "
                    "scene's " + std::to_string(m_scene.dimension));
    if (s.x.size() != n || s.v.size() != n || (s.a.size() != n && !s.a.empty()) || s.p.size() != n ||
        s.id.size() != n)
        throw Error("snapshot: it holds " + std::to_string(s.x.size()) + " fluid particles, the "
                    "scene makes " + std::to_string(n));
    m_step = s.step;
    m_time = s.time;
    m_dtScale = s.dtScale;
    m_fluid.x.upload(s.x);
    m_fluid.v.upload(s.v);
    if (m_fluid.a.size()) {  // a snapshot without it (output.acceleration off) starts from zero
        if (s.a.empty())
            m_fluid.a.zero();
        else
            m_fluid.a.upload(s.a);
    }
    m_fluid.p.upload(s.p);
    m_fluid.id.upload(s.id);
    if (m_fluid.hasWallFields()) {
        // A snapshot without them (another model's, or an older one) starts from "none".
        const bool fits = s.pWall.size() == n && s.rhoWall.size() == n;
        m_fluid.pWall.upload(fits ? s.pWall : std::vector<float>(n, -1.f));
        m_fluid.rhoWall.upload(fits ? s.rhoWall : std::vector<float>(n, -1.f));
    }
    // The boundaries where the snapshot left them (an older snapshot: where the scene puts them).
    if (!s.bodies.empty()) {
        m_boundary.setBodyStates(s.bodies);
        m_model->boundaryMoved(m_backend, m_boundary, m_kernel);  // Akinci's volumes where they are
    }
    m_fluid.xEval.copyFrom(m_fluid.x);
    // A render snapshot's density (its last step's evaluation), for drawing: the next step
    // evaluates its own.
    if (!s.rho.empty()) {
        if (s.rho.size() != n) throw Error("snapshot: a density per fluid particle expected");
        m_fluid.rho.upload(s.rho);
    }
    const FluidView f = fluidView();
    m_speedMax = static_cast<float>(reduce(
        m_backend, "state.speed", f.n, 0.f, SPH_LAMBDA(int i) { return length(xyz(f.v[i])); },
        SPH_LAMBDA(float a, float b) { return maxOf(a, b); }));
}

// ---------------------------------------------------------------------------------------------
// [SECTION] the step

// WCSPH: cfl h_M / (c0 + v_max); PCISPH: cfl h_M / max(v_max, sqrt(2 g H)) and the hydrostatic
// bound below; never above time.dt.
float Simulation::chooseDt() const {
    const TimeParams& t = m_scene.time;
    if (t.step == TimeStep::Fixed) return t.dt;
    const float h = m_derived.smoothingLength;
    float limit;
    if (m_scene.solver.type == SolverType::Wcsph) {
        limit = t.cfl * h / (m_derived.soundSpeed + m_speedMax);
    } else {
        const float g = length(m_scene.fluid.gravity), height = m_derived.referenceHeight;
        const float floorSpeed = std::sqrt(2.f * g * height);
        limit = t.cfl * h / std::max(m_speedMax, std::max(floorSpeed, 1e-6f));
        // The hydrostatic bound. A resting column is held by the pressure its solve builds from
        // the compression the state carries: a linear pressure has no divergence, so within a step
        // the iterations cannot remove that compression, and k of them build p = k relax delta
        // rho0 eps, delta = D / (gain dt^2) (pcisph.cpp). Holding rho0 g H at the floor with
        // k = min_iterations then needs eps_floor = g H gain dt^2 / (k relax D), and
        // eps_floor <= c eta gives the bound. Above it, the solve needs more iterations than
        // its minimum to hold the column and sits at eta, where an H/160 tank's solves stall
        // and the tank never rests (docs/method.md, "The PCISPH step": the formula predicts
        // eps_floor = 2.1 % at cfl 0.4 and 7 iterations, the H/40 tank carries 1.85 %).
        const SolverParams& sp = m_scene.solver;
        const float c = t.hydrostaticCompression;
        if (c > 0.f && g * height > 0.f) {
            const float gain = makeIntegrator(m_scene, 1.f).pressureGain();
            limit =
                std::min(limit, std::sqrt(float(sp.minIterations) * sp.relaxation *
                                          m_derived.pcisphDeltaFactor * c * sp.eta / (gain * g * height)));
        }
    }
    return std::min(t.dt, limit);
}


void Simulation::sortAndEvaluate(float dt) {
    const Integrator integ = makeIntegrator(m_scene, dt);
    FluidView f = fluidView();
    m_timer("neighbour_search", [&] {
        parallelFor(
            m_backend, "eval.position", f.n, SPH_LAMBDA(int i) {
                f.xEval[i] = toVec4(integ.evalPosition(xyz(f.x[i]), xyz(f.v[i]), f.lastAcceleration(i)));
            });
        m_grid.build(f.xEval, f.n, m_fluid.sortScratch());
        const int* order = m_grid.order();
        Buffer<Vec4>& target = m_fluid.sortTarget();
        auto reorder4 = [&](Buffer<Vec4>& b) {
            gather(m_backend, order, b.data(), target.data(), f.n);
            b.swap(target);
        };
        reorder4(m_fluid.x);
        reorder4(m_fluid.v);
        if (m_fluid.a.size()) reorder4(m_fluid.a);
        reorder4(m_fluid.xEval);
        gather(m_backend, order, m_fluid.p.data(), m_fluid.swap1.data(), f.n);
        m_fluid.p.swap(m_fluid.swap1);
        // The ids through the target's storage and back (no id-typed spare array).
        uint32_t* ids = reinterpret_cast<uint32_t*>(target.data());
        gather(m_backend, order, m_fluid.id.data(), ids, f.n);
        memory::copyWithin(m_backend, m_fluid.id.data(), ids, sizeof(uint32_t) * f.n);
        if (m_fluid.hasWallFields())  // P' and rho' may feed this step's solve
            for (Buffer<float>* b : {&m_fluid.pWall, &m_fluid.rhoWall}) {
                gather(m_backend, order, b->data(), m_fluid.swap1.data(), f.n);
                b->swap(m_fluid.swap1);
            }
    });
}

// The fluid's force and torque on dynamic body `body` from the wall terms of the solve: minus the
// mass times the wall accelerations (pressureAccel + viscosityAccel, as the solver's last pressure
// forces evaluated them: WCSPH with the densities, PCISPH with rho0; here on one lane, so to
// rounding where the solver's kernels shared the walks among lanes, sim/core/lanes.h, the same on
// both backends) of the particles whose
// nearest surface is the body (docs/bodies.md, "Forces on a body"). The torque takes each force
// at the particle: the wall terms are central (along x_i - x_k or x_i - x_ghost), so the lever
// arm along the pair's line gives the same moment. A reduction in the same order on both backends
// (reduceAlike): bit-identical at any thread count and between the CPU and CUDA.
template <class Terms>
BodyLoad wallTermsLoad(const PassContext& ctx, const Terms& terms, SurfaceList surfaces, int body,
                       Vec3 centre, const float* dens) {
    const FluidView f = ctx.f;
    const Integrator integ = ctx.integ;
    const float m = f.mass, rho0 = ctx.restDensity, far = ctx.kernel.supportRadius;
    return reduceAlike(
        ctx.backend, "body.wall_terms", f.n, BodyLoad{},
        SPH_LAMBDA(int i) {
            BodyLoad load;
            const Vec3 xi = xyz(f.xEval[i]);
            float phi;
            if (surfaces.nearest(xi, &phi) != body || !(phi < far)) return load;
            const float rhoi = dens ? dens[i] : rho0;
            Vec3 a = terms.pressureAccel(i, xi, f.p[i], rhoi, dens);
            a +=
                terms.viscosityAccel(i, xi, integ.evalVelocity(xyz(f.v[i]), f.lastAcceleration(i)), f.rho[i]);
            const Vec3 force = a * (-m);
            load.force = force;
            load.torque = cross(xi - centre, force);
            return load;
        },
        SPH_LAMBDA(BodyLoad a, BodyLoad b) { return BodyLoad{a.force + b.force, a.torque + b.torque}; });
}

// The momentum a restricting model's velocity change v' - v* took from body `body` (particles
// whose nearest surface at r' is the body): the impulse -m (v' - v*) and its moment about the
// body's centre at r'.
BodyLoad restrictionImpulse(Backend backend, const FluidView& f, const Vec4* xOut, const Vec4* vOut,
                            SurfaceList surfaces, int body, Vec3 centre, float far) {
    const float m = f.mass;
    const Vec4* vStar = f.v;
    return reduceAlike(
        backend, "body.restriction", f.n, BodyLoad{},
        SPH_LAMBDA(int i) {
            BodyLoad load;
            const Vec3 dv = xyz(vOut[i]) - xyz(vStar[i]);
            if (!(length2(dv) > 0.f)) return load;
            const Vec3 x = xyz(xOut[i]);
            float phi;
            if (surfaces.nearest(x, &phi) != body || !(phi < far)) return load;
            load.force = dv * (-m);
            load.torque = cross(x - centre, load.force);
            return load;
        },
        SPH_LAMBDA(BodyLoad a, BodyLoad b) { return BodyLoad{a.force + b.force, a.torque + b.torque}; });
}

void Simulation::exchangeRestrictionMomentum(float dt) {
    const FluidView f = m_fluid.endOfStepView(m_derived.mass);
    const RestrictionView end = m_fluid.restrictionView();
    for (int b : m_boundary.dynamicBodies()) {
        const BodyState st = m_boundary.bodyStates()[b];
        const BodyLoad j = restrictionImpulse(m_backend, f, end.restrictedPosition, end.restrictedVelocity,
                                              m_boundary.surfaces(), b, st.position,
                                              m_kernel.supportRadius);
        m_boundary.applyImpulse(b, j.force, j.torque);
        BodyLoad& total = m_lastLoads[b];
        total.force += j.force / dt;
        total.torque += j.torque / dt;
    }
}

BodyLoad Simulation::bodyLoad(int boundary) const {
    const auto it = m_lastLoads.find(boundary);
    if (it == m_lastLoads.end())
        throw Error("boundary " + std::to_string(boundary) + " is not a dynamic body");
    return it->second;
}

// The particles whose wall terms may not vanish at their evaluation positions (a free function:
// nvcc's extended lambdas may not live in a private member).
template <class Terms>
IndexList selectWallParticles(IndexSelection& selection, int n, const Terms& terms) {
    return selection.select(
        "wall_particles", n, SPH_LAMBDA(int i) { return !terms.wallFreeAtEval(i); });
}

// The solve of one attempt at the step (the passes: sim/solver/). Returns false when a rejection
// guard fails (nothing integrated: redo it).
template <class Terms>
bool Simulation::solve(const Terms& modelTerms, float dt, bool guarded) {
    PassContext ctx = passContext(dt);
    if (m_selectWalls)
        ctx.timed("wall_particles",
                  [&] { ctx.wallParticles = selectWallParticles(m_wallParticles, ctx.f.n, modelTerms); });
    const SolverParams& sp = m_scene.solver;
    const bool listPredicted = sp.type == SolverType::Pcisph && ctx.list.index &&
                               usesListPredictedDensity(m_scene.search.listPredictedDensity, m_speedMax * dt,
                                                        m_derived.smoothingLength);
    // The density pass records the wall particles' ghosts; the later passes read them.
    const GhostListView ghosts = ghostList(ctx, modelTerms, listPredicted);
    const Terms terms = withGhostList(modelTerms, ghosts);
    GhostListView recording = ghosts;
    recording.record = true;  // where it has storage (GhostListView::records)
    const float c0 = m_derived.soundSpeed;
    computeDensity(ctx, withGhostList(modelTerms, recording));
    const FluidParams& fluid = m_scene.fluid;
    computeNonPressureForces(
        ctx, terms,
        NonPressureParams{gravityOf(m_scene), fluid.viscosity == Viscosity::Artificial, fluid.viscosityAlpha, c0});

    const WallInputs wall = wallInputs(ctx.f);
    const PressureSolveResult solved =
        sp.type == SolverType::Wcsph
            ? solveWcsph(ctx, terms, WcsphParams{sp.gamma, c0, sp.clampNegativePressure}, wall)
            : solvePcisph(ctx, terms,
                          PcisphParams{m_derived.pcisphDeltaFactor / (ctx.integ.pressureGain() * dt * dt),
                                       sp.eta, sp.relaxation, sp.minIterations, sp.maxIterations,
                                       1.f - m_dtScale, sp.clampNegativePressure, listPredicted},
                          wall);
    m_stats.iterations = solved.iterations;
    m_stats.converged = solved.converged;
    m_stats.listPredictedDensity = listPredicted;

    // The damped settling phase, if any.
    const float damp = m_time < m_scene.damping.until
                           ? std::exp(-dt / static_cast<float>(m_scene.damping.timeScale))
                           : 1.f;
    if (guarded) {
        const StepGuards guards{sp.type == SolverType::Wcsph, m_scene.time.maxDensityError,
                                m_scene.time.cflMax,
                                double(m_scene.time.unconvergedTolerance) * sp.eta,
                                m_scene.limits.maxSpeedFactor * c0, damp};
        const std::string why = rejectionReason(ctx, solved, guards);
        if (!why.empty()) {
            m_stats.rejectReason = why;  // the last rejected attempt's
            return false;
        }
    }
    // The wall terms' reaction on the dynamic bodies, with this solve's final pressures.
    for (int b : m_boundary.dynamicBodies())
        m_solveLoads[b] = wallTermsLoad(ctx, terms, m_boundary.surfaces(), b,
                                        m_boundary.bodyStates()[b].position,
                                        sp.type == SolverType::Wcsph ? ctx.f.rho : nullptr);
    // A restricting model needs the start state (r^n, v^n), saved where integration frees it.
    const RestrictionView end = m_fluid.restrictionView();
    integrate(ctx, damp, m_scene.dimension == 2, m_model->restricts() ? &end : nullptr);
    if (fluid.viscosity == Viscosity::Xsph) {
        ctx.timed("xsph", [&] {
            Buffer<Vec4>& out = m_fluid.spareAfterIntegration();
            smoothVelocitiesXsph(ctx, fluid.xsphEpsilon, out.data());
            m_fluid.v.swap(out);
        });
    }
    return true;
}

// The ghost list of this solve's wall particles (ghost_fluid.h): with the neighbour list, for
// the models whose wall terms are ghost walks, over the selection's rows; none otherwise.
template <class Terms>
GhostListView Simulation::ghostList(const PassContext& ctx, const Terms& terms, bool atPrediction) {
    if constexpr (!requires { terms.ghosts.list; }) {
        return {};
    } else {
        // The prediction's ghosts follow the list's rule, stored or not.
        const GhostListView none = GhostListView::unstored(atPrediction);
        // The model's test, the one that chose the lanes and the selection (a Perea-Cordero
        // reading without ghost terms has the type but no ghosts).
        if (!ctx.list.index || !m_model->wallTermsAreGhostWalks() || ctx.f.n > GhostListView::kIndexMask)
            return none;
        // A row per position in the selection. Without one (search.wall_selection off) the
        // kernels walk: rows for every particle took 160 B a particle at 100k on an H100 for 3 %
        // of the step.
        const IndexList& selected = ctx.wallParticles;
        if (!selected.index) return none;
        const int rows = selected.room;
        const int lanes = ctx.lanesFor(terms);
        // As many ghosts a particle as the list has neighbours (a corner's seven images may
        // overflow and walk), shared by the lanes.
        m_ghostList.reserve(rows, lanes, (m_neighborList.capacity() + lanes - 1) / lanes);
        return m_ghostList.view(false, atPrediction);
    }
}

PassContext Simulation::passContext(float dt) {
    return PassContext{m_backend,
                       fluidView(),
                       fluidGrid(),
                       m_neighborList.view(),
                       m_kernel,
                       makeIntegrator(m_scene, dt),
                       m_scene.fluid.restDensity,
                       &m_timer,
                       IndexList{nullptr, m_fluid.size()},
                       m_wallLanes};
}

// How the model's wall fields of the last step enter this step's solve (WallCoupling).
WallInputs Simulation::wallInputs(const FluidView& f) const {
    const WallCoupling c = m_model->coupling();
    WallInputs w;
    w.pushThrough = c.pressure == PressureConsumer::Neighbours ? f.pWall : nullptr;
    const bool seeds = c.pressure == PressureConsumer::Increment || c.pressure == PressureConsumer::Replace;
    w.seed = seeds ? f.pWall : nullptr;
    w.replace = c.pressure == PressureConsumer::Replace;
    w.carriedDensity = c.carryDensity ? f.rhoWall : nullptr;
    return w;
}

// The end state's statistics (sim/solver/statistics.*) and the divergence check.
void Simulation::computeStats(float dt) {
    const PassContext ctx = passContext(dt);
    const EndStateParams params{m_derived.particleRadius, 2.f * m_scene.fluid.spacing,
                                m_boundary.surfaces(), m_derived.domain, m_scene.dimension == 2};
    // swap1 is free between the sorts: the per-particle phi of the first-layer pass.
    const EndStateTotals t = measureEndState(ctx, params, m_fluid.swap1.data(), m_statsScratch.data(), m_stats);
    m_pairCount = t.pairs;
    m_speedMax = t.speedMax;

    std::ostringstream why;
    if (t.nonFinite) why << t.nonFinite << " particles have a non-finite position or velocity";
    else if (t.lost > m_scene.limits.maxLostFraction * t.n)
        why << t.lost << " of " << t.n << " particles left the domain (limits.max_lost_fraction = "
            << m_scene.limits.maxLostFraction << ")";
    else if (t.speedMax > m_scene.limits.maxSpeedFactor * m_derived.soundSpeed)
        why << "a particle reached " << t.speedMax << " m/s, above "
            << m_scene.limits.maxSpeedFactor << " c0 = "
            << m_scene.limits.maxSpeedFactor * m_derived.soundSpeed << " m/s";
    if (!why.str().empty()) {
        std::ostringstream msg;
        msg << "diverged at step " << m_step + 1 << " (t = " << m_time + dt << " s): " << why.str();
        throw DivergenceError(msg.str());
    }
}

void Simulation::step() {
    const auto t0 = std::chrono::steady_clock::now();
    // Step rejection: a failing attempt is redone at half the step (nothing of it was written
    // but the pressure, which the next attempt recomputes); the smallest step is accepted as it
    // is, and the divergence check below decides about it.
    const TimeParams& tp = m_scene.time;
    const bool rejection =
        tp.rejection == AutoOnOff::On || (tp.rejection == AutoOnOff::Auto && tp.step == TimeStep::Cfl);
    const float dtFull = chooseDt();
    float dt = dtFull;
    m_stats.rejected = 0;
    m_stats.rejectReason.clear();
    m_evalTime = m_time;
    const float minScale = std::ldexp(1.f, -tp.maxRejections);
    for (;;) {
        const bool last = !rejection || m_dtScale <= minScale;
        dt = dtFull * (rejection ? m_dtScale : 1.f);
        sortAndEvaluate(dt);
        m_timer("boundary_prepare",
              [&] { m_model->prepare(m_backend, fluidView(), fluidGrid(), m_boundary.view()); });
        const BoundaryTerms terms = boundaryTerms();
        const bool accepted = std::visit([&](const auto& t) { return solve(t, dt, !last); }, terms);
        if (accepted) break;
        ++m_stats.rejected;
        m_dtScale = std::max(minScale, 0.5f * m_dtScale);
    }
    if (rejection) m_dtScale = std::min(1.f, m_dtScale * tp.growth);

    // The boundary model's restriction of the free end state (walls at t_n), the walls' motion to
    // t_{n+1}, then the model's projection onto them (docs/method.md, "Time step").
    StepContext ctx{m_backend, m_fluid.endOfStepView(m_derived.mass), m_boundary.view(), fluidGrid(),
                    m_kernel, dt, m_scene.fluid.restDensity, gravityOf(m_scene), m_scene.dimension};
    if (m_model->restricts()) {
        ctx.end = m_fluid.restrictionView();
        m_timer("boundary_restriction", [&] { m_model->restrictMotion(ctx); });
    }
    // Dynamic bodies (docs/bodies.md): the velocities from the wall terms' reaction, gravity (and
    // the settling phase's damping), then every boundary moves to t_{n+1}; a restricting model's
    // momentum exchange follows its projection onto the moved walls and enters the bodies'
    // velocities as an impulse; then contact.
    const float damp = m_time < m_scene.damping.until
                           ? std::exp(-dt / static_cast<float>(m_scene.damping.timeScale))
                           : 1.f;
    m_lastLoads.clear();
    for (int b : m_boundary.dynamicBodies()) {
        m_lastLoads[b] = m_solveLoads[b];
        m_boundary.updateBodyVelocity(b, m_solveLoads[b], gravityOf(m_scene), dt, damp);
    }
    m_timer("boundary_motion", [&] { m_boundary.advance(m_time, dt); });
    if (m_model->restricts()) {
        ctx.boundary = m_boundary.view();
        m_timer("boundary_restriction", [&] { m_model->afterWallsMoved(ctx); });
        if (!m_boundary.dynamicBodies().empty()) exchangeRestrictionMomentum(dt);
        m_fluid.acceptRestricted();
    }
    m_timer("boundary_contact", [&] { m_boundary.resolveContacts(); });
    if (m_boundary.moving()) m_model->boundaryMoved(m_backend, m_boundary, m_kernel);
    m_timer("stats", [&] { computeStats(dt); });
    m_stats.modelMetrics = m_model->metrics();

    m_time += dt;
    ++m_step;
    memory::synchronize(m_backend);
    m_stats.step = m_step;
    m_stats.time = m_time;
    m_stats.dt = dt;
    m_stats.msStep =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace orilla
