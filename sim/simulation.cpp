// One time step (docs/method.md, "Time step"): predicted evaluation state -> neighbour search ->
// density -> non-pressure forces -> pressure solve (WCSPH or PCISPH) -> integration -> the boundary
// model's restriction and seed -> statistics. Every pass is a parallelFor over one kernel source.
#include "sim/simulation.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/integrator.h"
#include "sim/mesh/mesh_boundary.h"
#include "sim/scene_loader.h"

namespace orilla {

// ---------------------------------------------------------------------------------------------
// [SECTION] derived parameters and initial state

namespace {
float fluidColumnHeight(const SceneDesc& s) {
    float lo = kHuge, hi = -kHuge;
    for (const auto& b : s.fluidBlocks) {
        lo = std::min(lo, b.box.min.z);
        hi = std::max(hi, b.box.max.z);
    }
    return hi - lo;
}

Box sceneBounds(const SceneDesc& s, float margin) {
    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (const auto& b : s.fluidBlocks) lo = vmin(lo, b.box.min), hi = vmax(hi, b.box.max);
    for (const auto& b : s.boundaries) lo = vmin(lo, b.box.min), hi = vmax(hi, b.box.max);
    const Vec3 m{margin, margin, margin};
    return Box{lo - m, hi + m};
}

// The density PCISPH drives particle i to. A step shortened by the step rejection (scale < 1)
// corrects the density error it starts with at the rate of a full step instead of all of it:
// PCISPH removes the whole error within any step, so at 1/16 of the step it drives the particles
// 16 times faster (the H/160 tank: 1.9 J -> 383 J of kinetic energy in five retried steps;
// docs/method.md, "Step rejection"). The target keeps (1 - scale) of the evaluation state's
// compression; a full step targets rho0, as published. (At namespace scope: nvcc refuses a local
// type captured by a device lambda.)
struct PcisphTarget {
    float rho0, keep;       // keep = 1 - scale
    const float* rhoEval;   // the density at the evaluation state
    SPH_HOST_DEVICE float at(int i) const {
        return keep > 0.f ? rho0 + keep * fmaxf(rhoEval[i] - rho0, 0.f) : rho0;
    }
};

// PCISPH's delta for a full neighbourhood on the initial lattice [Solenthaler & Pajarola 2009,
// eq. 8]: delta = 1 / (dt^2 gain * 2 m^2/rho0^2 * (|sum grad W|^2 + sum |grad W|^2)).
float pcisphDeltaFactor(const CubicSpline& k, float spacing, int dimension, float mass, float rho0) {
    const int r = static_cast<int>(std::ceil(k.supportRadius / spacing)) + 1;
    Vec3 sumGrad;
    double sumGrad2 = 0;
    for (int iz = -r; iz <= r; ++iz)
        for (int iy = (dimension == 3 ? -r : 0); iy <= (dimension == 3 ? r : 0); ++iy)
            for (int ix = -r; ix <= r; ++ix) {
                const Vec3 d{ix * spacing, iy * spacing, iz * spacing};
                const float dist = length(d);
                if (dist <= 0 || dist >= k.supportRadius) continue;
                const Vec3 g = k.gradW(d, dist);
                sumGrad += g;
                sumGrad2 += dot(g, g);
            }
    const double beta = 2.0 * double(mass) * mass / (double(rho0) * rho0);
    return static_cast<float>(1.0 / (beta * (dot(sumGrad, sumGrad) + sumGrad2)));
}
}  // namespace

GridGeometry::CellSize cellSizeOf(const SearchParams& s) {
    switch (s.cellSize) {
        case SearchCellSize::Support: return GridGeometry::CellSize::Support;
        case SearchCellSize::DoubleSupport: return GridGeometry::CellSize::DoubleSupport;
        case SearchCellSize::HalfSupport: return GridGeometry::CellSize::HalfSupport;
        case SearchCellSize::Auto: break;
    }
    // auto: the fastest measured — half-support cells on the 2-core CPU and on the H100 (1M
    // particles: 2.95 against 3.85 ms/step for the 27-cell walk, docs/BENCHMARKS.md).
    return GridGeometry::CellSize::HalfSupport;
}

DerivedParams deriveParams(const SceneDesc& s) {
    DerivedParams d;
    const float sp = s.fluid.spacing;
    d.particleRadius = 0.5f * sp;
    d.mass = s.fluid.restDensity * (s.dimension == 3 ? sp * sp * sp : sp * sp);
    d.supportRadius = s.fluid.supportFactor * sp;
    d.smoothingLength = 0.5f * d.supportRadius;
    d.referenceHeight = s.fluid.referenceHeight > 0 ? s.fluid.referenceHeight : fluidColumnHeight(s);
    const float g = length(s.fluid.gravity);
    d.soundSpeed = s.solver.soundSpeed > 0 ? s.solver.soundSpeed
                                           : 10.f * std::sqrt(2.f * g * d.referenceHeight);
    if (!(d.soundSpeed > 0))
        throw Error(s.sourcePath + ": /solver/sound_speed: c0 = 10 sqrt(2 g H) is 0 (no gravity); "
                                   "set solver.sound_speed");
    d.boundarySpacing = s.boundary.spacing * d.particleRadius;
    d.domain = s.domain ? *s.domain : sceneBounds(s, d.supportRadius);
    if (s.dimension == 2) d.domain.min.y = d.domain.max.y = 0;
    const CubicSpline k = CubicSpline::make(d.supportRadius, s.dimension);
    d.pcisphDeltaFactor = pcisphDeltaFactor(k, sp, s.dimension, d.mass, s.fluid.restDensity);
    return d;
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

Simulation::Simulation(const SceneDesc& scene, Backend backend)
    : m_scene(scene), m_backend(backend) {
    checkScene(scene);
    // c0 does not depend on where the samples lie; the model then says where they do, unless
    // the scene does.
    m_derived = deriveParams(scene);
    m_model = makeBoundaryModel(scene, m_derived.soundSpeed);
    const float offsetRf = scene.boundary.sampleOffset
                               ? *scene.boundary.sampleOffset
                               : m_model->defaultSampleOffset(scene.boundary.radiusFactor);
    m_derived.boundarySampleOffset = offsetRf * m_derived.particleRadius;
    m_kernel = CubicSpline::make(m_derived.supportRadius, scene.dimension);

    const Box& dom = m_derived.domain;
    GridGeometry geometry = GridGeometry::make(dom.min, dom.max, m_derived.supportRadius,
                                               scene.dimension, cellSizeOf(scene.search));
    geometry.prune = scene.search.prune;
    m_grid = NeighborGrid(backend, geometry);
    m_boundary.build(scene, backend, geometry, m_derived.boundarySpacing,
                     m_derived.boundarySampleOffset);
    m_model->initialize(backend, m_boundary, m_kernel);

    // Fluid lattice; particles closer to a wall than the model's rest distance (at least R_f)
    // are not created: a first layer squeezed against the wall starts the run with an explosion.
    m_derived.fillClearance =
        std::max(m_derived.particleRadius,
                 m_model->restDistance(m_kernel, scene.fluid.spacing, scene.dimension,
                                       m_derived.boundarySpacing) -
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
    m_fluid.allocate(backend, n);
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

    float vmax = 0;
    for (const auto& vi : v) vmax = std::max(vmax, length(xyz(vi)));
    m_speedMax = vmax;
    m_stats.modelMetrics.assign(m_model->metricNames().size(), 0.0);
}

Simulation::~Simulation() = default;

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
    return s;
}

void Simulation::setState(const SimState& s) {
    const size_t n = static_cast<size_t>(fluidCount());
    if (s.dimension != m_scene.dimension)
        throw Error("snapshot: dimension " + std::to_string(s.dimension) + " does not match the "
                    "scene's " + std::to_string(m_scene.dimension));
    if (s.x.size() != n || s.v.size() != n || s.a.size() != n || s.p.size() != n || s.id.size() != n)
        throw Error("snapshot: it holds " + std::to_string(s.x.size()) + " fluid particles, the "
                    "scene makes " + std::to_string(n));
    m_step = s.step;
    m_time = s.time;
    m_dtScale = s.dtScale;
    m_fluid.x.upload(s.x);
    m_fluid.v.upload(s.v);
    m_fluid.a.upload(s.a);
    m_fluid.p.upload(s.p);
    m_fluid.id.upload(s.id);
    if (m_fluid.hasWallFields()) {
        // A snapshot without them (another model's, or an older one) starts from "none".
        const bool fits = s.pWall.size() == n && s.rhoWall.size() == n;
        m_fluid.pWall.upload(fits ? s.pWall : std::vector<float>(n, -1.f));
        m_fluid.rhoWall.upload(fits ? s.rhoWall : std::vector<float>(n, -1.f));
    }
    m_fluid.xEval.copyFrom(m_fluid.x);
    const FluidView f = fluidView();
    m_speedMax = static_cast<float>(reduce(
        m_backend, "state.speed", f.n, 0.f, SPH_LAMBDA(int i) { return length(xyz(f.v[i])); },
        SPH_LAMBDA(float a, float b) { return fmaxf(a, b); }));
}

// ---------------------------------------------------------------------------------------------
// [SECTION] the step

template <class F>
void Simulation::timed(const char* pass, F&& f) {
    if (!m_profiling) return f();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    memory::synchronize(m_backend);
    m_passTimes[pass] +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// WCSPH: 0.4 h_M / (c0 + v_max); PCISPH: 0.4 h_M / max(v_max, sqrt(2 g H)); never above time.dt.
float Simulation::chooseDt() const {
    const TimeParams& t = m_scene.time;
    if (t.step == TimeStep::Fixed) return t.dt;
    const float h = m_derived.smoothingLength;
    float limit;
    if (m_scene.solver.type == SolverType::Wcsph) {
        limit = t.cfl * h / (m_derived.soundSpeed + m_speedMax);
    } else {
        const float floorSpeed =
            std::sqrt(2.f * length(m_scene.fluid.gravity) * m_derived.referenceHeight);
        limit = t.cfl * h / std::max(m_speedMax, std::max(floorSpeed, 1e-6f));
    }
    return std::min(t.dt, limit);
}

namespace {


Integrator makeIntegrator(const SceneDesc& s, float dt) {
    const IntegratorParams& p = s.integrator;
    Integrator in;
    in.modakSotelino = p.type == IntegratorType::ModakSotelino;
    in.implicitPressure = s.solver.type == SolverType::Pcisph;
    in.beta0 = p.beta0;
    in.beta1 = p.beta1;
    in.beta2 = p.beta2;
    in.dt = dt;
    return in;
}

// Tait equation of state [Monaghan 1994; Becker & Teschner 2007]: p = B((rho/rho0)^gamma - 1),
// B = c0^2 rho0 / gamma.
SPH_INLINE float taitPressure(float rho, float rho0, float B, float gamma, bool clampNegative) {
    const float p = B * (powf(rho / rho0, gamma) - 1.f);
    return clampNegative ? fmaxf(p, 0.f) : p;
}

struct ErrorSum {
    double positiveSum = 0;
    float maxError = -kHuge;
};

// The reduction of computeStats(). At namespace scope: nvcc's extended lambdas may not use a type
// local to a function in their parameter or return types.
struct StatsSum {
    double densityErrorSum = 0, kinetic = 0;
    float densityErrorMax = -kHuge, speedMax = 0;
    float nearWallErrorMax = 0, bulkErrorMax = 0;  // max(rho/rho0 - 1, 0) within / beyond 2 dp of a wall
    long long penetrating = 0, lost = 0, nonFinite = 0, pairs = 0, overlapping = 0;
    float minPhi = kHuge;  // the smallest phi >= 0 (the first layer's distance)
};

struct LayerSum {
    long long count = 0;
    double phi = 0;
};

}  // namespace

void Simulation::sortAndEvaluate(float dt) {
    const Integrator integ = makeIntegrator(m_scene, dt);
    FluidView f = fluidView();
    timed("neighbour_search", [&] {
        parallelFor(m_backend, "eval.position", f.n, SPH_LAMBDA(int i) {
            f.xEval[i] = toVec4(integ.evalPosition(xyz(f.x[i]), xyz(f.v[i]), xyz(f.a[i])));
        });
        m_grid.build(f.xEval, f.n);
        const int* order = m_grid.order();
        auto reorder4 = [&](Buffer<Vec4>& b) {
            gather(m_backend, order, b.data(), m_fluid.scratch4.data(), f.n);
            b.swap(m_fluid.scratch4);
        };
        reorder4(m_fluid.x);
        reorder4(m_fluid.v);
        reorder4(m_fluid.a);
        reorder4(m_fluid.xEval);
        gather(m_backend, order, m_fluid.p.data(), m_fluid.scratch1.data(), f.n);
        m_fluid.p.swap(m_fluid.scratch1);
        gather(m_backend, order, m_fluid.id.data(), m_fluid.scratchId.data(), f.n);
        m_fluid.id.swap(m_fluid.scratchId);
        if (m_fluid.hasWallFields())  // P' and rho' may feed this step's solve
            for (Buffer<float>* b : {&m_fluid.pWall, &m_fluid.rhoWall}) {
                gather(m_backend, order, b->data(), m_fluid.scratch1.data(), f.n);
                b->swap(m_fluid.scratch1);
            }
    });
}

template <class Terms>
bool Simulation::solve(const Terms& terms, float dt, bool guarded) {
    const Integrator integ = makeIntegrator(m_scene, dt);
    const FluidView f = fluidView();
    const GridView grid = fluidGrid();
    const CubicSpline k = m_kernel;
    const float m = f.mass, rho0 = m_scene.fluid.restDensity;
    const int n = f.n;

    // Density at the evaluation state: rho_i = sum_j m W_ij (+ the boundary model's term).
    timed("density", [&] {
        parallelFor(m_backend, "density", n, SPH_LAMBDA(int i) {
            const Vec3 xi = xyz(f.xEval[i]);
            float sum = 0;
            int count = 0;
            grid.forEachNeighbor(xi, k.supportRadius2, [&](int, Vec3, float r2) {
                sum += k.W(sqrtf(r2));
                ++count;
            });
            f.rho[i] = terms.density(i, xi, m * sum, f.xEval);
            f.neighbours[i] = count - 1;  // without i itself
        });
    });

    // Non-pressure accelerations at (xEval, vEval): gravity, Monaghan's artificial viscosity
    // [Monaghan 1992, eq. 4.1: Pi_ij = -alpha c0 h mu_ij / rho_ij], and the model's viscosity.
    const Vec3 gravity = gravityOf(m_scene);
    const bool artificial = m_scene.fluid.viscosity == Viscosity::Artificial;
    const float alphaVisc = m_scene.fluid.viscosityAlpha, c0 = m_derived.soundSpeed;
    timed("non_pressure", [&] {
        parallelFor(m_backend, "non_pressure", n, SPH_LAMBDA(int i) {
            const Vec3 xi = xyz(f.xEval[i]);
            const Vec3 vi = integ.evalVelocity(xyz(f.v[i]), xyz(f.a[i]));
            const float rhoi = f.rho[i];
            Vec3 acc = gravity;
            if (artificial) {
                const float h = k.smoothingLength, eps = 0.01f * h * h;
                grid.forEachNeighbor(xi, k.supportRadius2, [&](int j, Vec3 rij, float r2) {
                    const Vec3 vij = vi - integ.evalVelocity(xyz(f.v[j]), xyz(f.a[j]));
                    const float vr = dot(vij, rij);
                    if (vr >= 0.f) return;
                    const float mu = h * vr / (r2 + eps);
                    const float pij = -alphaVisc * c0 * mu / (0.5f * (rhoi + f.rho[j]));
                    acc -= k.gradW(rij, sqrtf(r2)) * (m * pij);
                });
            }
            acc += terms.viscosityAccel(i, xi, vi, rhoi);
            f.aOther[i] = toVec4(acc);
        });
    });

    // Pressure acceleration from the current p: a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij
    // plus the model's term. WCSPH divides by the particles' densities; PCISPH by rho0^2, as in
    // its derivation of delta [Solenthaler & Pajarola 2009, eq. 5] (and in SPlisHSPlasH).
    // A wall's P' with the `neighbours` consumer pushes through particle j on its neighbours only
    // (method.md, eq. 20): p_j + P'_j in the j-term, p_i alone in the i-term.
    const WallCoupling coupling = m_model->coupling();
    const float* pushThrough =
        coupling.pressure == PressureConsumer::Neighbours ? f.pWall : nullptr;
    auto pressureForces = [&](const float* dens) {
        parallelFor(m_backend, "pressure_force", n, SPH_LAMBDA(int i) {
            const Vec3 xi = xyz(f.xEval[i]);
            const float pi = f.p[i], rhoi = dens ? dens[i] : rho0;
            const float fi = pi / (rhoi * rhoi);
            Vec3 acc;
            grid.forEachNeighbor(xi, k.supportRadius2, [&](int j, Vec3 rij, float r2) {
                const float rhoj = dens ? dens[j] : rho0;
                const float pj = pushThrough ? f.p[j] + fmaxf(pushThrough[j], 0.f) : f.p[j];
                const float fj = pj / (rhoj * rhoj);
                acc -= k.gradW(rij, sqrtf(r2)) * (m * (fi + fj));
            });
            acc += terms.pressureAccel(i, xi, pi, rhoi, dens);
            f.aPressure[i] = toVec4(acc);
        });
    };

    const bool clampP = m_scene.solver.clampNegativePressure;
    // P' of the last step added to (increment) or replacing (replace) a particle's pressure.
    const float* wallSeed = coupling.pressure == PressureConsumer::Increment ||
                                    coupling.pressure == PressureConsumer::Replace
                                ? f.pWall
                                : nullptr;
    const bool replaceP = coupling.pressure == PressureConsumer::Replace;
    const float* carriedDensity = coupling.carryDensity ? f.rhoWall : nullptr;
    int iterations = 1;
    bool converged = true;
    float solveMaxError = 0;  // max rho / rho0 - 1 of the solve (the guard)
    double solveMeanError = 0;  // PCISPH: the mean positive error of its last iteration
    if (m_scene.solver.type == SolverType::Wcsph) {
        const float gamma = m_scene.solver.gamma, B = c0 * c0 * rho0 / gamma;
        timed("pressure", [&] {
            parallelFor(m_backend, "eos", n, SPH_LAMBDA(int i) {
                float p = taitPressure(f.rho[i], rho0, B, gamma, clampP);
                if (wallSeed && wallSeed[i] >= 0.f) p = replaceP ? wallSeed[i] : p + wallSeed[i];
                f.p[i] = p;
            });
            pressureForces(f.rho);
        });
    } else {
        // PCISPH [Solenthaler & Pajarola 2009, Algorithm 1]: predict, correct p by
        // relaxation * delta * error, until the mean positive density error is below eta (at least
        // min, at most max iterations). The relaxation (0.5) is ours: docs/method.md.
        const float delta = m_derived.pcisphDeltaFactor / (integ.pressureGain() * dt * dt);
        const float eta = m_scene.solver.eta;
        const float relax = m_scene.solver.relaxation;
        const int minIt = m_scene.solver.minIterations, maxIt = m_scene.solver.maxIterations;
        const PcisphTarget target{rho0, 1.f - m_dtScale, f.rho};
        timed("pressure", [&] {
            if (wallSeed) {
                // The solve starts from the wall's P' where it has one, from 0 elsewhere.
                parallelFor(m_backend, "pcisph.init_wall", n, SPH_LAMBDA(int i) {
                    f.p[i] = wallSeed[i] > 0.f ? wallSeed[i] : 0.f;
                });
                pressureForces(nullptr);
            } else {
                parallelFor(m_backend, "pcisph.init", n, SPH_LAMBDA(int i) {
                    f.p[i] = 0.f;
                    f.aPressure[i] = Vec4{};
                });
            }
            converged = false;
            for (iterations = 1; iterations <= maxIt; ++iterations) {
                const bool first = iterations == 1;
                parallelFor(m_backend, "pcisph.predict", n, SPH_LAMBDA(int i) {
                    f.xPred[i] = toVec4(terms.predictedPosition(
                        i, integ.endPosition(xyz(f.x[i]), xyz(f.v[i]), integ.alpha(xyz(f.aOther[i])),
                                             integ.alpha(xyz(f.aPressure[i])))));
                });
                parallelFor(m_backend, "pcisph.density", n, SPH_LAMBDA(int i) {
                    const Vec3 xp = xyz(f.xPred[i]);
                    float sum = 0;
                    // Candidates from the evaluation-state grid, distances at the prediction.
                    grid.forEachCandidateRange(xyz(f.xEval[i]), [&](int b, int e) {
                        for (int j = b; j < e; ++j) {
                            const float r2 = length2(xp - xyz(f.xPred[j]));
                            if (r2 < k.supportRadius2) sum += k.W(sqrtf(r2));
                        }
                    });
                    float rhoStar = terms.density(i, xp, m * sum, f.xPred);
                    // density_restriction carry: rho' starts the first error evaluation.
                    if (carriedDensity && first && carriedDensity[i] > 0.f) rhoStar = carriedDensity[i];
                    f.rhoPred[i] = rhoStar;
                    float p = f.p[i] + relax * delta * (rhoStar - target.at(i));
                    f.p[i] = clampP ? fmaxf(p, 0.f) : p;
                });
                // The error comes back while the pressure forces run (the one read-back of a
                // step's solve, asynchronous: reduceAsync).
                auto pendingError = reduceAsync(
                    m_backend, "pcisph.error", n, ErrorSum{},
                    SPH_LAMBDA(int i) {
                        const float e = f.rhoPred[i] / target.at(i) - 1.f;
                        return ErrorSum{e > 0.f ? double(e) : 0.0, e};
                    },
                    SPH_LAMBDA(ErrorSum a, ErrorSum b) {
                        return ErrorSum{a.positiveSum + b.positiveSum, fmaxf(a.maxError, b.maxError)};
                    });
                pressureForces(nullptr);
                const ErrorSum err = pendingError.get();
                solveMaxError = err.maxError;
                solveMeanError = err.positiveSum / n;
                if (iterations >= minIt && err.positiveSum / n < eta) {
                    converged = true;
                    break;
                }
            }
            if (iterations > maxIt) iterations = maxIt;
        });
    }
    m_stats.iterations = iterations;
    m_stats.converged = converged;

    // Integration (and the damped settling phase, if any).
    const float damp = m_time < m_scene.damping.until
                           ? std::exp(-dt / static_cast<float>(m_scene.damping.timeScale))
                           : 1.f;

    // Rejection guards (docs/method.md, "Step rejection"), before anything is written: the solve
    // converged, its density error did not explode, and the end velocity keeps the CFL number
    // and the speed below their limits.
    if (guarded) {
        if (m_scene.solver.type == SolverType::Wcsph)
            solveMaxError = reduce(
                m_backend, "guard.density", n, -kHuge,
                SPH_LAMBDA(int i) { return f.rho[i] / rho0 - 1.f; },
                SPH_LAMBDA(float a, float b) { return fmaxf(a, b); });
        const float vmax = reduce(
            m_backend, "guard.speed", n, 0.f,
            SPH_LAMBDA(int i) {
                const Vec3 acc = integ.alpha(xyz(f.aOther[i])) + integ.alpha(xyz(f.aPressure[i]));
                return length(integ.endVelocity(xyz(f.v[i]), acc) * damp);
            },
            SPH_LAMBDA(float a, float b) { return fmaxf(a, b); });
        std::ostringstream why;
        const float cfl = vmax * dt / k.smoothingLength;
        // A solve that stalls just above eta is stuck on the slow mode of a uniform compression
        // (a uniform pressure pushes nowhere but at the free surface: the resting H/80 tank's
        // mean error falls from 1.0096 % to 1.0024 % in 100 iterations); a shorter step does not
        // help it, so only a solve further off fails (docs/method.md, "Step rejection").
        if (!converged && solveMeanError > m_scene.time.unconvergedTolerance * m_scene.solver.eta)
            why << "PCISPH did not converge in " << iterations << " iterations (mean density error "
                << solveMeanError << ")";
        else if (!(solveMaxError <= m_scene.time.maxDensityError))
            why << "density error " << solveMaxError << " above time.max_density_error";
        else if (!(cfl <= m_scene.time.cflMax))
            why << "CFL number " << cfl << " above time.cfl_max";
        else if (!(vmax <= m_scene.limits.maxSpeedFactor * m_derived.soundSpeed))
            why << "speed " << vmax << " m/s above limits.max_speed_factor c0";
        if (!why.str().empty()) {
            m_stats.rejectReason = why.str();
            return false;
        }
    }
    const bool flat = m_scene.dimension == 2;
    // A restricting model needs the start state: r^n into xPred, v^n into aPressure (both free
    // once read here; StepContext::xStart / vStart).
    Vec4* saveX = m_model->restricts() ? f.xPred : nullptr;
    Vec4* saveV = m_model->restricts() ? f.aPressure : nullptr;
    timed("integrate", [&] {
        parallelFor(m_backend, "integrate", n, SPH_LAMBDA(int i) {
            const Vec3 x = xyz(f.x[i]), v = xyz(f.v[i]);
            const Vec3 other = integ.alpha(xyz(f.aOther[i])), pres = integ.alpha(xyz(f.aPressure[i]));
            if (saveX) {
                saveX[i] = f.x[i];
                saveV[i] = f.v[i];
            }
            const Vec3 acc = other + pres;
            Vec3 vn = integ.endVelocity(v, acc) * damp;
            Vec3 xn = integ.endPosition(x, v, other, pres);
            if (flat) vn.y = xn.y = 0.f;
            f.x[i] = toVec4(xn);
            f.v[i] = toVec4(vn);
            f.a[i] = toVec4(acc);
        });
    });

    // XSPH velocity smoothing [Monaghan 1989; Macklin & Mueller 2013, eq. 17], applied to
    // v_{n+1} after the position update: v_i += eps sum_j (m / rho_j) (v_j - v_i) W_ij.
    if (m_scene.fluid.viscosity == Viscosity::Xsph) {
        const float eps = m_scene.fluid.xsphEpsilon;
        Vec4* out = m_fluid.scratch4.data();
        timed("xsph", [&] {
            parallelFor(m_backend, "xsph", n, SPH_LAMBDA(int i) {
                const Vec3 vi = xyz(f.v[i]);
                Vec3 dv;
                grid.forEachNeighbor(xyz(f.xEval[i]), k.supportRadius2,
                                     [&](int j, Vec3, float r2) {
                                         dv += (xyz(f.v[j]) - vi) * (m / f.rho[j] * k.W(sqrtf(r2)));
                                     });
                out[i] = toVec4(vi + dv * eps);
            });
            m_fluid.v.swap(m_fluid.scratch4);
        });
    }
    return true;
}

void Simulation::computeStats(float dt) {
    const FluidView f = fluidView();
    const float rho0 = m_scene.fluid.restDensity, m = f.mass, h = m_derived.smoothingLength;
    const float rf = m_derived.particleRadius;
    const SurfaceList surfaces = m_boundary.surfaces();
    const Box dom = m_derived.domain;
    const bool flat = m_scene.dimension == 2;
    // phi of every particle, kept for the first-layer pass below (a mesh's distance is a BVH
    // query: evaluate it once). scratch1 is free between the sorts.
    float* phiOf = m_fluid.scratch1.data();
    const float nearWall = 2.f * m_scene.fluid.spacing;  // the near-wall zone of the issue-10 bands
    const StatsSum acc = reduce(
        m_backend, "stats", f.n, StatsSum{},
        SPH_LAMBDA(int i) {
            StatsSum a;
            const Vec3 x = xyz(f.x[i]), v = xyz(f.v[i]);
            const float e = f.rho[i] / rho0 - 1.f;
            a.densityErrorSum = e > 0.f ? e : 0.f;
            a.densityErrorMax = e;
            const float s2 = length2(v);
            a.kinetic = 0.5 * m * s2;
            a.speedMax = sqrtf(s2);
            if (!isFinite(x) || !isFinite(v)) a.nonFinite = 1;
            if (surfaces.count) {
                const float phi = surfaces.signedDistance(x);
                phiOf[i] = phi;
                if (phi < 0.f) a.penetrating = 1;
                if (phi < rf) a.overlapping = 1;
                if (phi >= 0.f) a.minPhi = phi;
                const float compression = e > 0.f ? e : 0.f;
                if (phi < nearWall) a.nearWallErrorMax = compression;
                else a.bulkErrorMax = compression;
            }
            const bool outside = x.x < dom.min.x || x.x > dom.max.x || x.z < dom.min.z ||
                                 x.z > dom.max.z || (!flat && (x.y < dom.min.y || x.y > dom.max.y));
            if (outside) a.lost = 1;
            a.pairs = f.neighbours[i];
            return a;
        },
        SPH_LAMBDA(StatsSum a, StatsSum b) {
            StatsSum c;
            c.densityErrorSum = a.densityErrorSum + b.densityErrorSum;
            c.kinetic = a.kinetic + b.kinetic;
            c.densityErrorMax = fmaxf(a.densityErrorMax, b.densityErrorMax);
            c.nearWallErrorMax = fmaxf(a.nearWallErrorMax, b.nearWallErrorMax);
            c.bulkErrorMax = fmaxf(a.bulkErrorMax, b.bulkErrorMax);
            c.speedMax = fmaxf(a.speedMax, b.speedMax);
            c.penetrating = a.penetrating + b.penetrating;
            c.overlapping = a.overlapping + b.overlapping;
            c.minPhi = fminf(a.minPhi, b.minPhi);
            c.lost = a.lost + b.lost;
            c.nonFinite = a.nonFinite + b.nonFinite;
            c.pairs = a.pairs + b.pairs;
            return c;
        });
    m_stats.densityErrorMean = acc.densityErrorSum / f.n;
    m_stats.densityErrorMax = acc.densityErrorMax;
    m_stats.densityErrorMaxNearWall = acc.nearWallErrorMax;
    m_stats.densityErrorMaxBulk = acc.bulkErrorMax;
    m_stats.kineticEnergy = acc.kinetic;
    m_stats.speedMax = acc.speedMax;
    m_stats.cflMax = acc.speedMax * dt / h;
    m_stats.penetrating = static_cast<long>(acc.penetrating);
    m_stats.overlapping = static_cast<long>(acc.overlapping);
    // The first fluid layer: the particles within R_f of the closest one's distance to a surface
    // (docs/method.md, "What to measure", separation); its mean phi in units of R_f.
    m_stats.firstLayerGap = 0;
    if (surfaces.count && acc.minPhi < kHuge) {
        const float upTo = acc.minPhi + rf;
        const LayerSum layer = reduce(
            m_backend, "stats.first_layer", f.n, LayerSum{},
            SPH_LAMBDA(int i) {
                const float phi = phiOf[i];
                LayerSum l;
                if (phi >= 0.f && phi < upTo) l.count = 1, l.phi = phi / rf;
                return l;
            },
            SPH_LAMBDA(LayerSum a, LayerSum b) { return LayerSum{a.count + b.count, a.phi + b.phi}; });
        if (layer.count) m_stats.firstLayerGap = layer.phi / layer.count;
    }
    m_stats.lost = static_cast<long>(acc.lost);
    m_pairCount = acc.pairs;
    m_speedMax = acc.speedMax;

    std::ostringstream why;
    if (acc.nonFinite) why << acc.nonFinite << " particles have a non-finite position or velocity";
    else if (acc.lost > m_scene.limits.maxLostFraction * f.n)
        why << acc.lost << " of " << f.n << " particles left the domain (limits.max_lost_fraction = "
            << m_scene.limits.maxLostFraction << ")";
    else if (acc.speedMax > m_scene.limits.maxSpeedFactor * m_derived.soundSpeed)
        why << "a particle reached " << acc.speedMax << " m/s, above "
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
        timed("boundary_prepare",
              [&] { m_model->prepare(m_backend, fluidView(), fluidGrid(), m_boundary.view()); });
        const BoundaryTerms terms = m_model->terms(m_boundary.view(), m_kernel);
        const bool accepted = std::visit([&](const auto& t) { return solve(t, dt, !last); }, terms);
        if (accepted) break;
        ++m_stats.rejected;
        m_dtScale = std::max(minScale, 0.5f * m_dtScale);
    }
    if (rejection) m_dtScale = std::min(1.f, m_dtScale * tp.growth);

    // The boundary model's restriction of the free end state (walls at t_n), the walls' motion to
    // t_{n+1}, then the model's projection onto them (docs/method.md, "Time step").
    StepContext ctx{m_backend, fluidView(), m_boundary.view(), fluidGrid(), m_kernel, dt,
                    m_scene.fluid.restDensity, gravityOf(m_scene), m_scene.dimension};
    if (m_model->restricts()) {
        ctx.xStart = m_fluid.xPred.data();
        ctx.vStart = m_fluid.aPressure.data();
        ctx.xOut = m_fluid.aOther.data();
        ctx.vOut = m_fluid.scratch4.data();
        timed("boundary_restriction", [&] { m_model->restrictMotion(ctx); });
    }
    timed("boundary_motion", [&] { m_boundary.advance(dt); });
    if (m_model->restricts()) {
        ctx.boundary = m_boundary.view();
        timed("boundary_restriction", [&] { m_model->afterWallsMoved(ctx); });
        m_fluid.x.swap(m_fluid.aOther);
        m_fluid.v.swap(m_fluid.scratch4);
    }
    timed("stats", [&] { computeStats(dt); });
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
