// The Perea-Cordero model's host side and its two per-step kernels (perea_cordero.h has the map).
#include "sim/boundary/perea_cordero.h"

#include <cmath>

#include "sim/boundary/boundary_model.h"
#include "sim/boundary/wall_fraction.h"
#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/core/select.h"

namespace orilla {

// The counters of the metrics (a reduction over the per-particle flags). At namespace scope: nvcc's
// extended lambdas may not use a function-local type in their signatures.
struct WallCounts {
    long long c[kWallFlagCount] = {};
};

namespace {

const char* const kMetricNames[kWallFlagCount] = {
    "pc_interacting", "pc_collision_hits", "pc_guard_slow", "pc_guard_isolated",
    "pc_guard_gradient", "pc_guard_alpha", "pc_alpha_clamped", "pc_density_clamped",
    "pc_projected", "pc_pressure_restricted", "pc_contact_layer"};

ContourConfig makeConfig(const SceneDesc& s, const DerivedParams& d) {
    const float particleRadius = d.particleRadius;
    const PereaCorderoParams& p = s.boundary.pereaCordero;
    ContourConfig c;
    c.thetaOnly = p.interactionTest == InteractionTest::ThetaOnly;
    c.thetaContact = p.thetaContact;
    c.thetaMin = p.thetaMin;
    const float rc = s.boundary.radiusFactor * particleRadius, delta = p.delta * particleRadius;
    c.lambda = particleRadius + rc + delta;
    c.contactBand = p.contactBand * particleRadius;
    c.hitRadius = p.collisionRadius == CollisionRadius::Lambda ? c.lambda : rc + delta;
    c.slip = p.slipForm;
    c.slipInteracting = p.slipSet == SlipSet::Interacting;
    c.estimate = p.velocityEstimate;
    c.alphaRobin = !p.alpha.has_value();
    c.alphaConstant = p.alpha.value_or(0.f);
    c.alphaMax = p.alphaMax;
    c.betaOverride = p.beta.value_or(-1.f);
    c.position = p.positionForm;
    c.exactContact = p.contactSurface == WallGeometry::Exact;
    c.eq20Dt = p.eq20Dt;
    c.eq20AlongGradient = p.eq20Form == Eq20Form::AlongGradient;
    c.pressure = p.pressureRestriction;
    c.density = p.densityRestriction;
    c.collisionPass = p.collisionPass;
    c.cornerPasses = p.cornerPasses;
    c.positionGain = d.positionGain;  // Integrator::restrictedVelocityGain()
    c.eta = s.solver.eta;
    c.wallDensity = p.wallDensity;
    c.wallForce = p.wallForce;
    c.wallForceRamp = p.wallForceRamp * s.fluid.spacing;
    // The prediction only matters to PCISPH; WCSPH has none.
    c.solverContact = p.solverContact && s.solver.type == SolverType::Pcisph;
    for (const BoundaryDesc& b : s.boundaries)
        if (isMoving(b)) c.movingWalls = true;
    return c;
}

class PereaCorderoModel : public BoundaryModel {
public:
    PereaCorderoModel(const SceneDesc& s, const DerivedParams& d) : m_scene(s), m_config(makeConfig(s, d)) {}
    const char* name() const override { return "perea_cordero"; }
    // Centres R_c + 2 delta behind the surface: contact (lambda from a centre) lies at R_f - delta
    // from the surface, delta inside the first layer's resting distance R_f (where the ghost fluid
    // holds it), so that the restriction and the projection catch a particle that approaches
    // the wall without ever carrying a resting layer (method.md, "Where the samples lie" and
    // "The contact distance").
    float defaultSampleOffset(float radiusFactor) const override {
        return radiusFactor + 2.f * m_scene.boundary.pereaCordero.delta;
    }
    // Contact, lambda from the sample centres (the fill keeps the first layer at least R_f from
    // the surface).
    float restDistance(const CubicSpline&, const DerivedParams& d, float, int) const override {
        return d.particleRadius * (1.f + m_scene.boundary.radiusFactor + m_scene.boundary.pereaCordero.delta);
    }
    void initialize(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) override {
        m_backend = backend;
        m_kernel = kernel;
        m_fractionTable = WallFraction::make(kernel, m_scene.dimension, m_scene.fluid.spacing);
        // A particle at contact lies lambda from a sample centre, the centres `offset` behind
        // the surface.
        m_contact = m_config.lambda - boundary.offset();
        m_sampleOffset = boundary.offset();
        if (m_config.wallDensity == WallDensity::SampleVolume)
            storeSampleVolumes(backend, boundary, kernel);
        std::vector<WallCondition> conds;
        for (const BoundaryDesc& b : m_scene.boundaries)
            conds.push_back(WallCondition{b.bc.gamma, b.bc.sigma, b.bc.value, b.beta});
        if (conds.empty()) conds.push_back(WallCondition{});
        m_conditions.setBackend(backend);
        m_conditions.upload(conds);
        m_counts.setBackend(backend);
        m_counts.upload(std::vector<WallCounts>(1));  // zero until the first step
        m_restricting = IndexSelection(backend);
    }
    void boundaryMoved(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) override {
        if (m_config.wallDensity == WallDensity::SampleVolume) storeSampleVolumes(backend, boundary, kernel);
    }
    void prepare(Backend backend, const FluidView& f, const GridView& fluidGrid,
                 const BoundaryView& wall) override;
    bool wallTermsAreGhostWalks() const override {
        return m_config.wallDensity == WallDensity::Ghost || m_config.wallForce == WallForce::Ghost;
    }
    BoundaryTerms terms(const BoundaryView& wall, const CubicSpline& kernel) const override {
        if (wallsAreContainerBoxes(m_scene)) return termsOf<PereaCorderoBoxTerms>(wall, kernel);
        return termsOf<PereaCorderoTerms>(wall, kernel);
    }
    template <class Terms>
    Terms termsOf(const BoundaryView& wall, const CubicSpline& kernel) const {
        Terms t;
        t.mode = m_config.wallDensity;
        t.force = m_config.wallForce;
        t.table = m_fractionTable;
        t.hydrostatic = m_hydrostatic.data();
        t.solverContact = m_config.solverContact;
        t.restDensity = m_scene.fluid.restDensity;
        t.contact = m_contact;
        t.farFromWalls = kernel.supportRadius;
        t.forceRamp = m_config.wallForceRamp;
        t.xEval = m_fluid.xEval;
        t.fraction = m_fraction.data();
        t.plane = nearestPlanes(wall.surfaces, kernel);
        t.wall = wall;
        t.kernel = kernel;
        t.ghosts = decltype(t.ghosts)::make(wall.surfaces, m_fluidGrid, m_fluid, t.plane,
                                            m_nearest.size() ? m_nearest.data() : nullptr, m_scene.fluid.restDensity, gravityOf(m_scene),
                                            kernel, m_scene.dimension == 2);
        return t;
    }
    bool needsGeometry() const {
        return m_config.solverContact || m_config.wallDensity == WallDensity::KernelFraction ||
               m_config.wallDensity == WallDensity::CalibratedFraction ||
               m_config.wallDensity == WallDensity::Renormalise ||
               m_config.wallDensity == WallDensity::Ghost ||
               m_config.wallForce != WallForce::None || m_config.contactBand > 0.f;
    }
    bool restricts() const override { return true; }
    WallCoupling coupling() const override {
        const ContourConfig& c = m_config;
        WallCoupling w;
        w.usesWallFields = true;
        w.pressure = c.pressure;
        w.carryDensity = c.density == DensityConsumer::Carry;
        return w;
    }

    void restrictMotion(StepContext& ctx) override;
    void afterWallsMoved(StepContext& ctx) override;

    std::vector<std::string> metricNames() const override {
        return std::vector<std::string>(kMetricNames, kMetricNames + kWallFlagCount);
    }
    // The counts where afterWallsMoved's reduction left them: read once the step's statistics
    // have waited for the device, so the step's passes never wait for this copy.
    std::vector<double> metrics() const override {
        std::vector<double> out(kWallFlagCount, 0.0);
        const WallCounts c = m_counts.download()[0];
        for (int b = 0; b < kWallFlagCount; ++b) out[b] = static_cast<double>(c.c[b]);
        return out;
    }

private:
    ContourKernel kernelFor(const StepContext& ctx) const {
        ContourKernel k;
        k.cfg = m_config;
        k.wall = ctx.boundary;
        k.conditions = m_conditions.data();
        k.kernel = ctx.kernel;
        k.dt = ctx.dt;
        k.mass = ctx.fluid.mass;
        k.restDensity = ctx.restDensity;
        k.gravity = ctx.gravity;
        if (m_config.contactBand > 0.f) {
            k.withContactLayer = true;
            k.plane = nearestPlanes(ctx.boundary.surfaces, ctx.kernel);
            k.contactLayer = m_contact + m_config.contactBand;
        }
        k.boxWalls = wallsAreBoxes(m_scene);
        k.samplesInFront = ContourKernel::samplesInFrontOf(m_sampleOffset);
        return k;
    }
    // Container boxes: the planes are evaluated where read (NearestPlanes), a byte a particle
    // stored for 16 B of plane and 4 of the nearest obstacle, which container boxes have none of.
    bool storesPlanes() const { return !wallsAreContainerBoxes(m_scene); }
    NearestPlanes nearestPlanes(const SurfaceList& surfaces, const CubicSpline& kernel) const {
        return NearestPlanes::make(m_plane.size() ? m_plane.data() : nullptr, m_nearSurface.data(), surfaces,
                                   kernel.supportRadius, m_scene.dimension == 2);
    }

    SceneDesc m_scene;
    ContourConfig m_config;  // the scene's switches, resolved once
    Backend m_backend = Backend::Cpu;
    CubicSpline m_kernel;
    WallFraction m_fractionTable;
    float m_contact = 0;
    float m_sampleOffset = 0;  // how far the samples lie behind the surface (negative: in front)
    // Per particle at the evaluation state (prepare): (grad gamma, gamma) and (grad phi, phi).
    Buffer<Vec4> m_fraction, m_plane;  // m_plane: empty in container boxes (storesPlanes)
    Buffer<unsigned char> m_nearSurface;  // container boxes: a surface within the support (NearestPlanes)
    int m_prepared = -1;               // the particle count the arrays were sized for
    Buffer<Vec4> m_hydrostatic;  // hydrostatic wall force: the wall regions' gravity term at xEval
    Buffer<int> m_nearest;       // ghost fluid: the nearest obstacle at xEval (nearestPlaneAndObstacle)
    FluidView m_fluid;      // the evaluation state's arrays (xEval; the ghost fluid reads p)
    GridView m_fluidGrid;   // on xEval
    Buffer<WallCondition> m_conditions;
    Buffer<WallCounts> m_counts;  // the last step's metrics (afterWallsMoved), in the backend's memory
    IndexSelection m_restricting;  // with a wall selection: the particles the full restriction runs over
};

}  // namespace

// The wall geometry of every particle at its evaluation point: the fluid fraction gamma of its
// kernel with its gradient, and the nearest surface's distance phi with its normal grad phi
// (central differences of the exact signed distance). Only particles within the support of a
// wall are evaluated; the others get gamma = 1 and phi = "far".
void PereaCorderoModel::prepare(Backend backend, const FluidView& f, const GridView& fluidGrid,
                                const BoundaryView& wall) {
    m_fluid = f;
    m_fluidGrid = fluidGrid;
    if (!needsGeometry()) return;
    // Only the arrays the configured terms read (the ghost fluid, the default, reads the plane).
    const bool withFraction = m_config.wallDensity == WallDensity::KernelFraction ||
                              m_config.wallDensity == WallDensity::CalibratedFraction ||
                              m_config.wallDensity == WallDensity::Renormalise ||
                              m_config.wallForce == WallForce::Mirrored ||
                              m_config.wallForce == WallForce::Hydrostatic;
    const bool withHydrostatic = m_config.wallForce == WallForce::Hydrostatic;
    const bool withGhosts =
        m_config.wallDensity == WallDensity::Ghost || m_config.wallForce == WallForce::Ghost;
    const bool withPlanes = storesPlanes();
    if (m_prepared != f.n) {
        m_prepared = f.n;
        for (Buffer<Vec4>* b : {&m_fraction, &m_plane, &m_hydrostatic}) {
            const bool used = b == &m_plane ? withPlanes : (b == &m_fraction ? withFraction : withHydrostatic);
            b->setBackend(backend);
            b->resize(used ? f.n : 0);
        }
        m_nearest.setBackend(backend);
        m_nearest.resize(withPlanes && withGhosts ? f.n : 0);
        m_nearSurface.setBackend(backend);
        m_nearSurface.resize(withPlanes ? 0 : f.n);
    }
    const WallFraction table = m_fractionTable;
    const SurfaceList surfaces = wall.surfaces;
    const float far = m_kernel.supportRadius, e = 1e-3f * m_kernel.supportRadius;
    const bool flat = m_scene.dimension == 2;
    Vec4* fraction = withFraction ? m_fraction.data() : nullptr;
    Vec4* plane = withPlanes ? m_plane.data() : nullptr;
    Vec4* hydrostatic = withHydrostatic ? m_hydrostatic.data() : nullptr;
    int* nearest = m_nearest.size() ? m_nearest.data() : nullptr;
    unsigned char* nearSurface = m_nearSurface.size() ? m_nearSurface.data() : nullptr;
    const Vec3 gravity = gravityOf(m_scene);
    const Vec4* xEval = f.xEval;
    parallelFor(backend, "perea_cordero.wall_geometry", f.n, SPH_LAMBDA(int i) {
        const Vec3 x = xyz(xEval[i]);
        if (nearSurface && !fraction) {  // container boxes: the byte only (NearestPlanes)
            nearSurface[i] = surfaces.within<true>(x, far);
            return;
        }
        const Vec4 pl = nearest ? surfaces.nearestPlaneAndObstacle(x, e, flat, far, nearest + i)
                                : surfaces.nearestPlane(x, e, flat, far);
        if (plane) plane[i] = pl;
        if (nearSurface) nearSurface[i] = pl.w < far;
        if (hydrostatic) hydrostatic[i] = Vec4{};
        if (!fraction) return;
        fraction[i] = table.packedFraction(surfaces, x, pl.w, far);
        if (withHydrostatic && pl.w < far) hydrostatic[i] = toVec4(table.hydrostaticWallAccel(gravity, surfaces, x, flat));
    });
}

// A particle the restriction leaves as it is: no sample within the support of r^n (the box
// walls' bound, sampleClearance), outside the contact layer, and no sample within the hit radius
// of the segment [r^n, r*] (Algorithm 3's skip). write(i) gives it what the full pass below gives
// such a particle, by the same operations (v' = v*, r' = r*, no P', rho' or flags), and returns
// true; for any other particle it writes nothing and returns false. Its own pass over every
// particle needs none of the walks' registers, and the full pass then runs over the rest only
// (restrictMotion).
struct UnrestrictedParticle {
    ContourKernel K;
    FluidView f;
    const Vec4* xStart;
    Vec4* xOut;
    Vec4* vOut;
    bool flat;
    SPH_HOST_DEVICE bool write(int i) const {
        const Vec3 x0 = xStart ? xyz(xStart[i]) : xyz(f.xEval[i]);
        const float clearance = K.sampleClearance(x0);
        if (!(clearance >= K.kernel.supportRadius)) return false;
        const Vec3 xs = xyz(f.x[i]), vs = xyz(f.v[i]);
        const Vec3 ub{};  // no sample within the support: no boundary frame (bid = -1 below)
        const Vec3 w = vs - ub;
        const float epsV = 1e-6f * K.kernel.supportRadius / K.dt;
        const bool slow = length(w) < epsV;
        if (K.withContactLayer && K.plane.distance(i, xyz(f.xEval[i])) < K.contactLayer && !slow)
            return false;
        Vec3 v1 = ub + w;
        if (flat) v1.y = 0.f;
        Vec3 r1 = xs + (v1 - vs) * (K.cfg.positionGain * K.dt);
        if (K.cfg.collisionPass && !(clearance >= length(r1 - x0) + K.cfg.hitRadius)) return false;
        if (flat) r1.y = 0.f;
        xOut[i] = toVec4(r1);
        vOut[i] = toVec4(v1);
        f.pWall[i] = -1.f;
        f.rhoWall[i] = -1.f;
        f.wallFlags[i] = 0u;
        return true;
    }
};

// Stage 3 of a step (method.md, "One time step"): every particle at once, Jacobi style — it reads
// the free state (x = r*, v = v*, xStart = r^n, vStart = v^n, rho, p) and writes v', r', P', rho'
// and the flags into separate arrays, each particle its own: so the passes below may take the
// particles in any order (a CUDA selection's).
void PereaCorderoModel::restrictMotion(StepContext& ctx) {
    const ContourKernel K = kernelFor(ctx);
    const ContourConfig c = K.cfg;
    const FluidView f = ctx.fluid;
    const GridView fluid = ctx.fluidGrid;
    const Vec4* xStart = ctx.end.startPosition;
    Vec4* xOut = ctx.end.restrictedPosition;
    Vec4* vOut = ctx.end.restrictedVelocity;
    const CubicSpline W = K.kernel;
    const float h2 = W.supportRadius2, dt = K.dt, m = K.mass, rho0 = K.restDensity;
    const float gAbs = length(K.gravity);
    const Vec3 up = gAbs > 0.f ? K.gravity / (-gAbs) : Vec3{0.f, 0.f, 1.f};
    const bool flat = ctx.dimension == 2;
    const UnrestrictedParticle unrestricted{K, f, xStart, xOut, vOut, flat};

    auto restrictOne = SPH_LAMBDA(int i) {
        if (unrestricted.write(i)) return;
        const Vec3 x0 = xStart ? xyz(xStart[i]) : xyz(f.xEval[i]);
        const Vec3 xs = xyz(f.x[i]), vs = xyz(f.v[i]);
        uint32_t flags = 0;

        // No sample within the support of r^n (box walls: their distance bounds the samples'):
        // the sample walks below would find nothing, so they are skipped; the results are the
        // same. Algorithm 3's pass below is skipped on its own bound.
        const float clearance = K.sampleClearance(x0);
        const bool farFromSamples = clearance >= W.supportRadius;

        // The boundary whose frame the particle is restricted in: that of its nearest sample
        // (static walls all share the rest frame: one walk less).
        int bid = -1;
        float nearest2 = kHuge;
        if (c.movingWalls && !farFromSamples)
            K.wall.grid.forEachNeighbor(x0, h2, [&](int k, Vec3, float r2) {
                if (r2 < nearest2) nearest2 = r2, bid = K.wall.boundaryId[k];
            });
        // The wall velocity v + omega x r of that boundary at the particle (rigid_motion.h).
        const Vec3 ub = bid >= 0 ? K.wall.surfaces.items[bid].velocityAt(x0) : Vec3{};
        const Vec3 w = vs - ub;  // velocity in the boundary's frame (docs/bodies.md: u = v + omega x r at the particle)
        const float wlen = length(w);

        // eq. 1 and the interaction test (Algorithm 2, lines 2-5).
        bool interacting = false;
        if (!farFromSamples)
            K.wall.grid.forEachNeighbor(x0, h2, [&](int k, Vec3 rik, float r2) {
                if (!c.movingWalls && r2 < nearest2) nearest2 = r2, bid = K.wall.boundaryId[k];
                const float dlen = sqrtf(r2);
                if (!interacting && dlen > 0.f) interacting = K.interacts(w, wlen, -rik, dlen);
            });
        const WallCondition cond = K.conditions[bid >= 0 ? bid : 0];
        const float beta = c.betaOverride >= 0.f ? c.betaOverride : cond.beta;
        const float epsV = 1e-6f * W.supportRadius / dt;
        const bool slow = wlen < epsV;
        if (interacting && slow) flags |= kWallGuardSlow;
        const bool isolated = f.neighbours[i] <= 0;
        if (interacting && isolated) flags |= kWallGuardIsolated;

        // The velocity the restriction acts on (eq. 6 and its readings), in the boundary frame.
        const Vec3 xe = xyz(f.xEval[i]);
        const float rhoi = f.rho[i];
        const Vec3 ve = interacting && !slow && !isolated
                            ? K.estimateVelocity(fluid, f.xEval, f.v, f.rho, xe, rhoi, ub, w)
                            : w;

        // eqs. 10-15: alpha of the Robin condition on the normal component zeta = v.n of u:
        // A = |value| / |gamma d_n zeta + sigma zeta|, d_n zeta = sum_j V_j (zeta_j - zeta_i) grad W_ij . n.
        auto robinAlpha = [&](Vec3 u, Vec3 n) {
            if (!c.alphaRobin) return c.alphaConstant;
            const float zeta = dot(u, n);
            float dnZeta = 0.f;
            if (cond.gamma != 0.f)
                fluid.forEachNeighbor(xe, h2, [&](int j, Vec3 rij, float r2) {
                    const float zj = dot(xyz(f.v[j]) - ub, n);
                    dnZeta += m / f.rho[j] * (zj - zeta) * dot(W.gradW(-rij, sqrtf(r2)), n);
                });
            const float denom = fabsf(cond.gamma * dnZeta + cond.sigma * zeta);
            // eps_A in the denominator's units: a velocity (Dirichlet) or a rate (Neumann, Robin).
            const float epsA = 1e-6f * length(u) / (cond.gamma != 0.f ? W.supportRadius : 1.f);
            float a;
            if (denom < epsA) {
                a = cond.value == 0.f ? 0.f : c.alphaMax;
                flags |= kWallGuardAlpha;
            } else {
                a = fabsf(cond.value) / denom;
            }
            if (a > c.alphaMax) a = c.alphaMax, flags |= kWallAlphaClamped;
            return a;
        };

        // eqs. 2-9: the restricted velocity, with alpha from eqs. 10-15.
        Vec3 wr = w;
        float alpha = c.alphaRobin ? 0.f : c.alphaConstant;
        Vec3 normal;
        if (interacting && !slow) {
            const float velen = length(ve);
            auto inSlipSet = [&](Vec3 d, float dlen) {
                return !c.slipInteracting || K.aligned(ve, velen, d, dlen);
            };
            normal = K.meanNormal(x0, inSlipSet);
            alpha = robinAlpha(ve, normal);
            if (c.slip == SlipForm::MeanNormal) {
                wr = ContourKernel::applyNormal(ve, normal, alpha, beta);
            } else {
                const Vec3 vt = K.perSampleTangential(x0, ve, rhoi, c.slip == SlipForm::AsPrinted,
                                                      inSlipSet);
                wr = (ve - vt) * (-alpha) + vt * beta;  // eq. 9: -alpha v_n + beta v_t
            }
            wr = K.cornerPasses(x0, wr, alpha, dt);
            flags |= kWallInteracting;
        } else if (K.withContactLayer && K.plane.distance(i, xe) < K.contactLayer && !slow) {
            // The contact layer (contact_band; docs/method.md, "Near-wall density"): the wall
            // force holds a resting first layer just off contact, so the eq. 1 test no longer
            // sees it; it still gets the wall's conditions, in the exact surface normal.
            // Tangential: beta (no slip drags it along a moving plate). Normal: a solid wall
            // (value 0) is one-sided, so a particle not reaching it keeps its normal velocity; an
            // inflow wall (value != 0) gives it the normal speed of eq. 9 off the wall,
            // alpha |v_n|, approaching or not.
            if (beta != 1.f || cond.value != 0.f) {
                const Vec3 n = -xyz(K.plane.at(i, xe));  // into the wall
                const float zeta = dot(w, n);
                const Vec3 wt = w - n * zeta;
                const Vec3 wn = cond.value == 0.f ? n * zeta : n * (-robinAlpha(w, n) * fabsf(zeta));
                wr = wn + wt * beta;
            }
            flags |= kWallContactLayer;
        }
        Vec3 v1 = ub + wr;
        if (flat) v1.y = 0.f;

        // Position: the integrator's end position with the restricted velocity (eqs. 16-17 as an
        // option); the projection of afterWallsMoved() follows.
        Vec3 r1 = xs + (v1 - vs) * (c.positionGain * dt);
        if (c.position == PositionForm::AdvanceRate && (flags & kWallInteracting)) {
            // eqs. 16-17: r' = r + d_bar (1 - lambda / |d_bar|), d_bar the mean of d_k over K'_i.
            Vec3 dbar;
            int count = 0;
            K.wall.grid.forEachNeighbor(x0, h2, [&](int, Vec3 rik, float r2) {
                const float dlen = sqrtf(r2);
                if (dlen > 0.f && K.aligned(w, wlen, -rik, dlen)) dbar -= rik, ++count;
            });
            if (count > 0) {
                dbar = dbar / float(count);
                const float len = length(dbar);
                if (len > 0.f) r1 = x0 + dbar * (1.f - c.lambda / len);
            }
        }

        // Algorithm 3: a hit the interaction stage did not see (no aligned sample within h, or a
        // step longer than h) — the segment [r^n, r] passes within the hit radius of a sample.
        // The particle stops at the entry point p_e of the first lambda-sphere, its velocity is
        // restricted with the mean normal at p_e, and it moves on for the rest of the step; the
        // rest is tested again (a corner), up to three segments.
        // Skipped where no sample lies within the hit radius of [r^n, r'] (the first segment;
        // a later one follows a hit only): r' may differ from r* (the contact layer above).
        if (c.collisionPass && !(clearance >= length(r1 - x0) + c.hitRadius)) {
            Vec3 a = x0;
            float remaining = 1.f;  // fraction of the step left
            for (int segment = 0; segment < 3; ++segment) {  // the third hit stops the particle
                const Vec3 s = r1 - a;
                if (!(length2(s) > 0.f)) break;
                const Vec3 pad{c.lambda, c.lambda, c.lambda};
                float tEntry = 2.f;
                K.wall.grid.forEachRangeInBox(vmin(a, r1) - pad, vmax(a, r1) + pad,
                                 [&](int b, int e) {
                                     for (int k = b; k < e; ++k) {
                                         const Vec3 ck = xyz(K.wall.x[k]);
                                         if (!(dot(s, ck - a) > 0.f)) continue;
                                         if (segmentDistance(a, s, ck) >= c.hitRadius) continue;
                                         const float t = segmentEntry(a, s, ck, c.lambda);
                                         if (t < tEntry) tEntry = t;
                                     }
                                 });
                if (tEntry > 1.f) break;
                const Vec3 pe = a + s * tEntry;
                remaining *= 1.f - tEntry;
                const Vec3 n = K.meanNormal(pe, [](Vec3, float) { return true; });
                Vec3 wc = v1 - ub;
                if (length2(n) > 0.f) wc = ContourKernel::applyNormal(wc, n, alpha, 1.f);
                wc = K.cornerPasses(pe, wc, alpha, remaining * dt);
                v1 = ub + wc;
                if (flat) v1.y = 0.f;
                a = pe;
                // The last segment allowed: stop at the contact point rather than go on untested.
                r1 = segment == 2 ? pe : pe + v1 * (remaining * dt);
                flags |= kWallCollision;
            }
        }
        if (flat) r1.y = 0.f;

        // eq. 20: P' = rho^2 |dv| / (2 m dt |sum_j grad W_ij|), dv = v' - v* (method.md: the dt the
        // printed equation drops is a switch), and eqs. 21-22: rho' from Bernoulli along the step.
        float pWall = -1.f, rhoWall = -1.f;
        const Vec3 dv = v1 - vs;
        if ((flags & (kWallInteracting | kWallCollision)) && !slow && !isolated &&
            length2(dv) > 0.f) {
            Vec3 sumGrad;
            float sumAbs = 0.f;
            fluid.forEachNeighbor(xe, h2, [&](int, Vec3 rij, float r2) {
                const Vec3 g = W.gradW(rij, sqrtf(r2));
                sumGrad += g;
                sumAbs += length(g);
            });
            const float gradLen = length(sumGrad);
            if (gradLen < 0.05f * sumAbs || !(gradLen > 0.f)) {
                flags |= kWallGuardGradient;
            } else {
                const float rhoRef = c.pressure == PressureConsumer::Increment ? rhoi : rho0;
                // A pressure at i pushes its neighbours along sum_j grad W_ij: only that part of
                // dv is what P' can produce (eq20_form; the printed equation matches |dv|).
                const float dvPart = c.eq20AlongGradient ? maxOf(dot(dv, sumGrad) / gradLen, 0.f)
                                                         : length(dv);
                pWall = K.wallPressure(rhoRef, dvPart, gradLen);
                flags |= kWallPressure;
                if (c.density != DensityConsumer::Off) {
                    const float dz = dot(xs - r1, up);  // z* - z', against gravity
                    const float denom = f.p[i] + rhoi * gAbs * dz +
                                        0.5f * rhoi * (length2(vs) - length2(v1));
                    if (denom > 1e-3f * rho0 * gAbs * W.supportRadius) {
                        float rw = rhoi * pWall / denom;
                        const float lo = rho0 * (1.f - 5.f * c.eta), hi = rho0 * (1.f + 5.f * c.eta);
                        if (rw < lo || rw > hi) {
                            rw = rw < lo ? lo : hi;
                            flags |= kWallDensityClamped;
                        }
                        rhoWall = rw;
                    }
                }
            }
        }
        xOut[i] = toVec4(r1);
        vOut[i] = toVec4(v1);
        f.pWall[i] = pWall;
        f.rhoWall[i] = rhoWall;
        f.wallFlags[i] = flags;
    };
    if (!m_selectWalls) {
        parallelFor(ctx.backend, "perea_cordero.restrict", f.n, restrictOne);
        return;
    }
    // Where the step selects its wall particles (search.wall_selection): the unrestricted ones in
    // a pass of their own, then the full pass over the rest (8-10 % of the 1M dam break), in
    // warps of their own. In one kernel the 79 registers of the walks held the whole pass at
    // 24 % occupancy, 0.22 ms of the 1M step (H100, docs/BENCHMARKS.md). The same values: each
    // particle takes the same path.
    uint32_t* flagsOut = f.wallFlags;
    parallelFor(
        ctx.backend, "perea_cordero.restrict_unrestricted", f.n, SPH_LAMBDA(int i) {
            if (!unrestricted.write(i)) flagsOut[i] = kWallRestrictionPending;
        });
    const IndexList near = m_restricting.select(
        "perea_cordero.restrict_select", f.n,
        SPH_LAMBDA(int i) { return flagsOut[i] == kWallRestrictionPending; });
    parallelForSelected(ctx.backend, "perea_cordero.restrict", near, restrictOne);
}

// Stage 4-5: the contact projection against the walls at t_{n+1}, then a = (v' - v^n)/dt for the
// particles whose velocity the wall changed. contact_surface samples (printed): up to three sweeps
// r <- r_ck + lambda (r - r_ck)/|r - r_ck| for every sample closer than lambda, the spheres'
// envelope. exact (default): up to three sweeps (a corner) onto the contact distance from the
// nearest exact surface, the flat wall the wall force and the solver's contact assume, and an
// approaching normal velocity there is removed (a solid wall's Robin alpha is 0) — docs/method.md,
// "The contact surface".
void PereaCorderoModel::afterWallsMoved(StepContext& ctx) {
    const ContourKernel K = kernelFor(ctx);
    const ContourConfig c = K.cfg;
    const FluidView f = ctx.fluid;
    Vec4* xOut = ctx.end.restrictedPosition;
    Vec4* vOut = ctx.end.restrictedVelocity;
    const Vec4* vStart = ctx.end.startVelocity;
    const float lambda2 = c.lambda * c.lambda, dt = K.dt, contact = m_contact;
    const bool project = c.position == PositionForm::ContactProjection;
    const bool exact = project && c.exactContact && K.wall.surfaces.count > 0;
    const bool flat = ctx.dimension == 2;
    const float eps = 1e-3f * K.kernel.supportRadius;
    parallelFor(ctx.backend, "perea_cordero.project", f.n, SPH_LAMBDA(int i) {
        uint32_t flags = f.wallFlags[i];
        Vec3 r = xyz(xOut[i]);
        bool velocityChanged = (flags & (kWallInteracting | kWallCollision)) != 0;
        if (exact) {
            const SurfaceList surfaces = K.wall.surfaces;
            for (int sweep = 0; sweep < 3; ++sweep) {
                float phi;
                const int s = surfaces.nearest(r, &phi);
                if (s < 0 || !(phi < contact)) break;
                const Vec3 n = surfaces.items[s].unitNormal(r, eps, flat);  // into the fluid
                if (!(length2(n) > 0.f)) break;
                r += n * (contact - phi);
                const Vec3 ub = surfaces.items[s].velocityAt(r);
                Vec3 v = xyz(vOut[i]);
                const float vn = dot(v - ub, n);
                if (vn < 0.f) {
                    v -= n * vn;
                    vOut[i] = toVec4(v);
                    velocityChanged = true;
                }
                flags |= kWallProjected;
            }
        } else if (project) {
            for (int sweep = 0; sweep < 3; ++sweep) {
                bool moved = false;
                const Vec3 at = r;
                K.wall.grid.forEachCandidateRange(at, [&](int b, int e) {
                    for (int k = b; k < e; ++k) {
                        const Vec3 ck = xyz(K.wall.x[k]);
                        const Vec3 d = r - ck;
                        const float d2 = dot(d, d);
                        if (d2 >= lambda2 || d2 <= 0.f) continue;
                        r = ck + d * (c.lambda / sqrtf(d2));
                        moved = true;
                    }
                });
                if (!moved) break;
                flags |= kWallProjected;
            }
        }
        if (project) {
            if (flat) r.y = 0.f;
            xOut[i] = toVec4(r);
        }
        if (velocityChanged && vStart && f.a) f.a[i] = toVec4((xyz(vOut[i]) - xyz(vStart[i])) / dt);
        f.wallFlags[i] = flags;
    });

    const uint32_t* flagsArray = f.wallFlags;
    reduceInto(
        ctx.backend, "perea_cordero.metrics", f.n, WallCounts{},
        SPH_LAMBDA(int i) {
            WallCounts w;
            const uint32_t fl = flagsArray[i];
            for (int b = 0; b < kWallFlagCount; ++b) w.c[b] = (fl >> b) & 1u;
            return w;
        },
        SPH_LAMBDA(WallCounts a, WallCounts b) {
            for (int k = 0; k < kWallFlagCount; ++k) a.c[k] += b.c[k];
            return a;
        },
        m_counts.data());
}

std::unique_ptr<BoundaryModel> makePereaCordero(const SceneDesc& scene, const DerivedParams& derived) {
    return std::make_unique<PereaCorderoModel>(scene, derived);
}

}  // namespace orilla
