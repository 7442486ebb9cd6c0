// Perea & Cordero, "Modelling the Fluid-Boundary Interaction in SPH" (University of Seville, in
// Spanish): contour particles that enter no fluid sum and restrict the free velocity and position
// of the fluid particles that reach them (the equations below cite the paper's numbers;
// docs/method.md, "Perea-Cordero", restates the method and says how each printed formula was
// read).
//
// The kernels of one step (PereaCorderoModel::restrict, perea_cordero.cpp):
//   1. restriction (Jacobi: reads v*, r*, rho, P of the free dynamics, writes v', r', P', rho'):
//      eq. 1 interaction test, eqs. 2-9 velocity with the corner passes, eqs. 10-15 alpha,
//      eq. 20 P', eqs. 21-22 rho', Algorithm 3 collision pass;
//   2. (after the walls moved to t_{n+1}) the contact projection of every particle and the
//      acceleration a = (v' - v^n) / dt for the integrators that carry one.
// Everything a kernel needs is in ContourKernel, a trivially copyable struct with host/device
// member functions, so that unit tests call the same functions the kernels do.
#pragma once

#include <cstdint>

#include "sim/boundary/boundary_set.h"
#include "sim/boundary/ghost_fluid.h"
#include "sim/boundary/wall_fraction.h"
#include "sim/fluid.h"
#include "sim/grid.h"
#include "sim/kernel.h"

namespace orilla {

// The kernel terms: no wall force ("the wall acts kinematically"); the density gets the wall's
// share (WallDensity, scene.h); the PCISPH prediction keeps particles at contact (solverContact),
// as the restriction will: without it the prediction lets a first-layer particle sink into the
// wall under its own pressure and its predicted density falls, so the solver never loads it.
// kShapes: the walls the ghosts may meet (ghost_fluid.h); PereaCorderoBoxTerms where they are
// container boxes.
template <WallShapes kShapes>
struct PereaCorderoTermsOf {
    WallDensity mode = WallDensity::None;
    WallForce force = WallForce::None;
    WallFraction table;             // calibrated_fraction: the lattice correction
    bool solverContact = false;
    float restDensity = 1000;
    float contact = 0;              // distance from the surface of a particle at contact
    float farFromWalls = 0;         // phi beyond which nothing is cached (the support radius)
    float forceRamp = 0;            // distance beyond contact over which the wall force fades in
    const Vec4* xEval = nullptr;
    const Vec4* fraction = nullptr; // per particle at xEval: (grad gamma, gamma)
    NearestPlanes plane;            // per particle at xEval: (grad phi, phi) of the nearest surface
    const Vec4* hydrostatic = nullptr;  // per particle at xEval: the wall regions' gravity term
    BoundaryView wall;              // sample_volume: samples with V_k in x.w
    CubicSpline kernel;
    GhostFluidOf<kShapes> ghosts;  // wall_density / wall_force ghost (ghost_fluid.h)

    SPH_HOST_DEVICE float gammaAt(int i, Vec3 x) const {
        return linearisedFraction(fraction[i], xyz(xEval[i]), x, 0.f);
    }
    // Exactly no wall term at xEval (see Akinci2012Terms): only the readings whose terms are
    // ghost sums (none without ghosts) are known to vanish; the fractions' terms run everywhere.
    SPH_HOST_DEVICE bool wallFreeAtEval(int i) const {
        const bool ghostDensity = mode == WallDensity::None || mode == WallDensity::Ghost;
        const bool ghostForce = force == WallForce::None || force == WallForce::Ghost;
        if (!ghostDensity || !ghostForce) return false;
        return (mode == WallDensity::None && force == WallForce::None) || ghosts.noPlanesNear(i);
    }
    // The ghosts' planes are those at xEval: without any, the ghost sums are 0 at every position.
    static constexpr bool kWallFreeAtEveryPosition = true;
    // The ghost walks can be shared by lanes (lanes.h, search.wall_lanes); the fractions' terms
    // have no walk to share (sample_volume's is left whole).
    bool sharesWallWalks() const { return mode == WallDensity::Ghost || force == WallForce::Ghost; }
    SPH_HOST_DEVICE float density(int i, Vec3 x, float fluidSum, const Vec4* at, Lanes lanes = {}) const {
        switch (mode) {
            case WallDensity::Ghost:
                return fluidSum + ghosts.density(i, x, at, lanes);
            case WallDensity::KernelFraction: return fluidSum + restDensity * (1.f - gammaAt(i, x));
            case WallDensity::CalibratedFraction: {
                const float phi = plane.distance(i, xyz(xEval[i]));
                const float corr = phi < farFromWalls ? table.lookup(table.latticeCorrection, phi) : 0.f;
                return fluidSum + restDensity * (1.f - gammaAt(i, x) + corr);
            }
            case WallDensity::Renormalise: {
                // Floor of gamma: a particle deep in a 3-D corner (gamma ~ 1/8) stays bounded.
                const float g = gammaAt(i, x);
                return fluidSum / (g > 0.1f ? g : 0.1f);
            }
            case WallDensity::SampleVolume: {
                float sum = 0;
                wall.grid.forEachNeighbor(x, kernel.supportRadius2, [&](int k, Vec3, float r2) {
                    sum += wall.x[k].w * kernel.W(sqrtf(r2));
                });
                return fluidSum + restDensity * sum;
            }
            default: return fluidSum;
        }
    }
    // The predicted end position, kept at contact distance from the nearest surface (its plane
    // at the evaluation point).
    SPH_HOST_DEVICE Vec3 predictedPosition(int i, Vec3 xp) const {
        if (!solverContact || !plane.nearSurface(i)) return xp;
        const Vec3 xe = xyz(xEval[i]);
        // Beyond contact by more than the step's reach, holdAtContact returns xp whatever the
        // normal (its phi at xp is at least phi - |xp - xe|): the normal's central differences
        // are left out there (1e-4 of the support covers the rounding, about 1e-6 of it).
        if (plane.distance(i, xe) - length(xp - xe) > contact + 1e-4f * farFromWalls) return xp;
        return holdAtContact(plane.at(i, xe), xe, xp, contact);
    }
    // The wall region's share of the pressure force (wall_force): the symmetric SPH term over a
    // virtual fluid behind the wall at p_i (mirrored: (2 p_i rho0 / rho_i^2) grad gamma) or at
    // the hydrostatic continuation p_i + rho0 g.u (hydrostatic: plus the moments' term).
    // With a ramp the force fades in over forceRamp beyond contact (smoothstep of the distance
    // at x): a particle at contact is held by the restriction alone, as in the paper, so the
    // velocity conditions keep reaching the first layer (docs/method.md, "Near-wall density").
    SPH_HOST_DEVICE Vec3 pressureAccel(int i, Vec3 x, float pi, float rhoi, const float* dens,
                                       Lanes lanes = {}) const {
        if (force == WallForce::None) return Vec3{};
        if (force == WallForce::Ghost) return ghosts.pressureAccel(i, x, pi, rhoi, dens, lanes);
        float w = 1.f;
        if (forceRamp > 0.f) {
            const Vec4 pl = plane.at(i, xyz(xEval[i]));
            if (!(pl.w < farFromWalls)) return Vec3{};  // gamma = 1 there: no wall share
            const float phi = pl.w + dot(xyz(pl), x - xyz(xEval[i]));
            const float t = (phi - contact) / forceRamp;
            if (t <= 0.f) return Vec3{};
            if (t < 1.f) w = t * t * (3.f - 2.f * t);
        }
        Vec3 a = xyz(fraction[i]) * (2.f * pi * restDensity / (rhoi * rhoi));
        if (force == WallForce::Hydrostatic) a += xyz(hydrostatic[i]);
        return a * w;
    }
    SPH_HOST_DEVICE Vec3 viscosityAccel(int, Vec3, Vec3, float, Lanes = {}) const { return Vec3{}; }
    bool addsPressure() const { return true; }
    bool addsViscosity() const { return false; }
};

using PereaCorderoTerms = PereaCorderoTermsOf<WallShapes::Any>;
using PereaCorderoBoxTerms = PereaCorderoTermsOf<WallShapes::ContainerBoxes>;

// Per-particle outcome bits (FluidView::wallFlags; counted into the metrics).
enum WallFlag : uint32_t {
    kWallInteracting = 1u << 0,   // eq. 1 test passed: velocity restricted
    kWallCollision = 1u << 1,     // Algorithm 3 segment hit
    kWallGuardSlow = 1u << 2,     // |v*| < eps_v: velocity, P', rho' skipped
    kWallGuardIsolated = 1u << 3, // no fluid neighbour: v = v*, P', rho' skipped
    kWallGuardGradient = 1u << 4, // |sum grad W| < eps_grad: P', rho' skipped
    kWallGuardAlpha = 1u << 5,    // Robin denominator < eps_A
    kWallAlphaClamped = 1u << 6,  // A > alpha_max
    kWallDensityClamped = 1u << 7,  // rho' clamped to rho0 (1 +- 5 eta)
    kWallProjected = 1u << 8,     // the contact projection moved the particle
    kWallPressure = 1u << 9,      // P' computed
    kWallContactLayer = 1u << 10, // in the contact layer, not marked by eq. 1: beta, inflow speed
};
// Within restrictMotion only: a particle its full pass has still to take (overwritten there).
constexpr uint32_t kWallRestrictionPending = 1u << 31;
static_assert((kWallInteracting | kWallCollision) == kWallRestricted, "the renderer reads these as 'restricted'");
constexpr int kWallFlagCount = 11;  // bits 0..10 above, one metrics.csv column each

// Per-boundary condition of eqs. 10-15 (indexed by boundary id).
struct WallCondition {
    float gamma = 0, sigma = 1, value = 0;  // Robin gamma d_n zeta + sigma zeta = value
    float beta = 1;                         // tangential factor
};

struct ContourConfig {
    bool thetaOnly = false;     // interaction_test theta_only
    float thetaContact = 0.f, thetaMin = 0.866f;
    float lambda = 0;           // contact distance R_f + R_c + delta from a sample centre
    float contactBand = 0;      // the contact layer: phi < contact distance + band (exact surface)
    float hitRadius = 0;        // Algorithm 3: R_c + delta (body) or lambda
    SlipForm slip = SlipForm::MeanNormal;
    bool slipInteracting = false;  // slip_set interacting (K'_i)
    VelocityEstimate estimate = VelocityEstimate::Free;
    bool alphaRobin = true;
    float alphaConstant = 0, alphaMax = 1;
    float betaOverride = -1;    // < 0: each boundary's beta
    PositionForm position = PositionForm::ContactProjection;
    bool exactContact = true;   // contact_surface exact: project to the surface, not the spheres
    bool eq20Dt = true;
    bool eq20AlongGradient = true;  // P' from dv . sum grad W / |sum grad W| (else |dv|)
    PressureConsumer pressure = PressureConsumer::Off;
    DensityConsumer density = DensityConsumer::OutputOnly;
    bool collisionPass = true;
    int cornerPasses = 3;
    float positionGain = 1;     // d r_{n+1} / d (dt v_{n+1}): 1 symplectic Euler, 1/2 Modak-Sotelino
    float eta = 0.01f;          // PCISPH target (rho' clamp)
    bool movingWalls = false;   // some boundary has a rigid velocity
    WallDensity wallDensity = WallDensity::None;
    WallForce wallForce = WallForce::None;
    float wallForceRamp = 0;    // [m]
    bool solverContact = false;
};

struct ContourKernel {
    ContourConfig cfg;
    BoundaryView wall;
    const WallCondition* conditions = nullptr;  // per boundary id
    CubicSpline kernel;
    float dt = 0, mass = 0, restDensity = 1000;
    Vec3 gravity;
    // The contact layer (contact_band > 0): per particle at xEval (grad phi, phi) of the nearest
    // surface, and the layer's extent in phi (contact distance + band).
    bool withContactLayer = false;
    NearestPlanes plane;
    float contactLayer = 0;
    // Every wall is a box (wallsAreBoxes): the surfaces' signed distance at a point bounds its
    // distance to every sample from below (an obstacle's is exact, a container's is that of
    // its faces' planes), less samplesInFront. false: no such bound (meshes).
    bool boxWalls = false;
    float samplesInFront = 0;
    // Samples `offset` behind a box's faces (negative: in front): in front, an edge's or a
    // corner's sample lies up to sqrt(3) times that from the box.
    static float samplesInFrontOf(float offset) { return offset < 0.f ? -1.7321f * offset : 0.f; }

    // No sample lies nearer x0 than this (-kHuge: no bound known). The margin covers the
    // rounding of the distances: 1e-3 h, and 1e-5 of the coordinates' size far from the origin.
    SPH_HOST_DEVICE float sampleClearance(Vec3 x0) const {
        if (!boxWalls) return -kHuge;
        const float margin = 1e-3f * kernel.supportRadius + 1e-5f * (fabsf(x0.x) + fabsf(x0.y) + fabsf(x0.z));
        return wall.surfaces.signedDistance(x0) - samplesInFront - margin;
    }

    // Contact within the step (eq. 1 with the proximity test of method.md): sample k at d from the
    // particle is approached (theta_k > theta_contact) and reached: |d| - lambda <= dt v.d^.
    SPH_HOST_DEVICE bool reachesContact(Vec3 v, float vlen, Vec3 d, float dlen, float cosMin,
                                        float within) const {
        const float vd = dot(v, d);
        if (!(vd > cosMin * vlen * dlen)) return false;
        return dlen - cfg.lambda <= within * vd / dlen;
    }
    // The test that marks a particle as interacting with sample k.
    SPH_HOST_DEVICE bool interacts(Vec3 v, float vlen, Vec3 d, float dlen) const {
        if (cfg.thetaOnly) return dot(v, d) >= cfg.thetaMin * vlen * dlen;
        return reachesContact(v, vlen, d, dlen, cfg.thetaContact, dt);
    }
    // K'_i membership (eq. 1: theta_k >= theta_min).
    SPH_HOST_DEVICE bool aligned(Vec3 v, float vlen, Vec3 d, float dlen) const {
        return dot(v, d) >= cfg.thetaMin * vlen * dlen;
    }

    // Mean-normal estimate from the relative positions (eqs. 2-9, slip_form mean_normal):
    // n = normalise(sum_k W(d_k) d^_k), pointing from the fluid into the wall, over the samples
    // within the support of p that `select(d, |d|)` keeps. Zero when none.
    template <class Select>
    SPH_HOST_DEVICE Vec3 meanNormal(Vec3 p, Select&& select) const {
        Vec3 n;
        wall.grid.forEachNeighbor(p, kernel.supportRadius2, [&](int k, Vec3 rik, float r2) {
            const float dlen = sqrtf(r2);
            if (dlen <= 0.f) return;
            const Vec3 d = -rik;  // r_ck - p
            if (!select(d, dlen)) return;
            n += d * (kernel.W(dlen) / dlen);
        });
        const float len = length(n);
        return len > 0.f ? n / len : Vec3{};
    }

    // Tangential part by per-sample projections (eq. 8 with the projector it names, slip_form
    // per_k): v_t = sum_k w_k (v - (v.d^_k) d^_k) / sum_k w_k; as_printed keeps the printed
    // prefactor m_i / (2 rho_i) and the unnormalised sum of eq. 8.
    template <class Select>
    SPH_HOST_DEVICE Vec3 perSampleTangential(Vec3 p, Vec3 v, float rhoi, bool asPrinted,
                                             Select&& select) const {
        Vec3 sum;
        float weight = 0;
        wall.grid.forEachNeighbor(p, kernel.supportRadius2, [&](int k, Vec3 rik, float r2) {
            const float dlen = sqrtf(r2);
            if (dlen <= 0.f) return;
            const Vec3 d = -rik;
            if (!select(d, dlen)) return;
            const Vec3 dh = d / dlen;
            const float w = kernel.W(dlen);
            sum += (v - dh * dot(v, dh)) * w;
            weight += w;
        });
        if (asPrinted) return sum * (mass / (2.f * rhoi));
        return weight > 0.f ? sum / weight : v;
    }

    // The velocity the restriction acts on, in the boundary frame (w = v - u_b): v* itself
    // (free), its Shepard average sum_j V_j w_j W_ij / sum_j V_j W_ij (j including i), or printed
    // eq. 6, rho_i sum_j m_j (w_j/rho_j^2 - w_i/rho_i^2) W_ij — about 0 in a uniform flow.
    SPH_HOST_DEVICE Vec3 estimateVelocity(const GridView& fluid, const Vec4* at, const Vec4* v,
                                          const float* rho, Vec3 xi, float rhoi, Vec3 ub,
                                          Vec3 wi) const {
        if (cfg.estimate == VelocityEstimate::Free) return wi;
        Vec3 sum;
        float weight = 0;
        const bool shepard = cfg.estimate == VelocityEstimate::Shepard;
        fluid.forEachNeighbor(xi, kernel.supportRadius2, at, [&](int j, Vec3, float r2) {
            const float wij = kernel.W(sqrtf(r2));
            const Vec3 wj = xyz(v[j]) - ub;
            if (shepard) {
                sum += wj * (mass / rho[j] * wij);
                weight += mass / rho[j] * wij;
            } else {
                sum += (wj / (rho[j] * rho[j]) - wi / (rhoi * rhoi)) * (mass * wij);
            }
        });
        if (shepard) return weight > 0.f ? sum / weight : wi;
        return sum * rhoi;
    }

    // eq. 20 solved for P': |dv / dt| = m (2 P' / rho^2) |sum_j grad W_ij|, i.e.
    // P' = rho^2 |dv| / (2 m dt |sum_j grad W_ij|); the printed equation drops the dt (eq20_dt).
    SPH_HOST_DEVICE float wallPressure(float rhoRef, float dvLength, float sumGradLength) const {
        return rhoRef * rhoRef * dvLength / (2.f * mass * (cfg.eq20Dt ? dt : 1.f) * sumGradLength);
    }

    // Corner passes 2..cornerPasses (method.md, "Corners"): remove what still drives the particle
    // at p into samples that the velocity approaches within theta_min and reaches within `within`
    // seconds, with a normal from those samples only. alpha as in pass 1.
    SPH_HOST_DEVICE Vec3 cornerPasses(Vec3 p, Vec3 v, float alpha, float within) const {
        const float epsV = 1e-6f * kernel.supportRadius / dt;
        for (int pass = 1; pass < cfg.cornerPasses; ++pass) {
            const float len = length(v);
            if (!(len > epsV)) break;
            const Vec3 n = meanNormal(p, [&](Vec3 d, float dlen) {
                return aligned(v, len, d, dlen) &&
                       reachesContact(v, len, d, dlen, cfg.thetaMin, within);
            });
            if (length2(n) == 0.f) break;
            const float vn = dot(v, n);
            if (!(vn > 0.f)) break;
            v -= n * ((1.f + alpha) * vn);
        }
        return v;
    }

    // eq. 2: v' = -alpha v_n + beta v_t, v_n the part along n (only an approaching one: a
    // particle leaving the wall keeps its normal velocity).
    SPH_HOST_DEVICE static Vec3 applyNormal(Vec3 v, Vec3 n, float alpha, float beta) {
        const float vn = dot(v, n);
        if (!(vn > 0.f)) return v * beta;
        const Vec3 normal = n * vn;
        return normal * (-alpha) + (v - normal) * beta;
    }
};

// Point where the segment a + t s (t in [0, 1]) first comes within `radius` of c; returns t, or a
// value > 1 when it never does.
SPH_HOST_DEVICE inline float segmentEntry(Vec3 a, Vec3 s, Vec3 c, float radius) {
    const Vec3 ac = a - c;
    const float c0 = dot(ac, ac) - radius * radius;
    if (c0 <= 0.f) return 0.f;
    const float s2 = dot(s, s);
    if (s2 <= 0.f) return 2.f;
    const float b = dot(ac, s);
    const float disc = b * b - s2 * c0;
    if (disc < 0.f || b >= 0.f) return 2.f;
    return (-b - sqrtf(disc)) / s2;
}

// Distance from c to the segment a + t s, t in [0, 1].
SPH_HOST_DEVICE inline float segmentDistance(Vec3 a, Vec3 s, Vec3 c) {
    const float s2 = dot(s, s);
    float t = s2 > 0.f ? dot(c - a, s) / s2 : 0.f;
    t = t < 0.f ? 0.f : (t > 1.f ? 1.f : t);
    return length(a + s * t - c);
}

}  // namespace orilla
