#include "sim/solver/forces.h"

#include "sim/boundary/boundary_model.h"
#include "sim/core/parallel.h"

namespace orilla {

// Non-pressure accelerations at (xEval, vEval): gravity, Monaghan's artificial viscosity
// [Monaghan 1992, eq. 4.1: Pi_ij = -alpha c0 h mu_ij / rho_ij], and the model's viscosity.
template <class Terms>
void computeNonPressureForces(const PassContext& ctx, const Terms& terms, const NonPressureParams& params) {
    const FluidView f = ctx.f;
    const FluidNeighbors neighbors = ctx.neighbors();
    const CubicSpline k = ctx.kernel;
    const Integrator integ = ctx.integ;
    const float m = f.mass;
    const Vec3 gravity = params.gravity;
    const bool artificial = params.artificialViscosity;
    const float alphaVisc = params.viscosityAlpha, c0 = params.soundSpeed;
    ctx.timed("non_pressure", [&] {
        parallelFor(
            ctx.backend, "non_pressure", f.n, SPH_LAMBDA(int i) {
                const Vec3 xi = xyz(f.xEval[i]);
                const Vec3 vi = integ.evalVelocity(xyz(f.v[i]), f.lastAcceleration(i));
                const float rhoi = f.rho[i];
                Vec3 acc = gravity;
                if (artificial) {
                    const float h = k.smoothingLength, eps = 0.01f * h * h;
                    neighbors.forEachWithGradient(
                        i, xi, [&](int j, Vec3 rij, float r2, const PairGradient& gradW) {
                            const Vec3 vij = vi - integ.evalVelocity(xyz(f.v[j]), f.lastAcceleration(j));
                            const float vr = dot(vij, rij);
                            if (vr >= 0.f) return;
                            const float mu = h * vr / (r2 + eps);
                            const float pij = -alphaVisc * c0 * mu / (0.5f * (rhoi + f.rho[j]));
                            acc -= gradW() * (m * pij);
                        });
                }
                f.aOther[i] = toVec4(acc);  // the model's term follows in its own kernel
            });
        if (!terms.addsViscosity()) return;
        parallelForSelected(
            ctx.backend, "non_pressure.wall", ctx.wallParticles, ctx.lanesFor(terms),
            SPH_LAMBDA(int i, Lanes lanes) {
                const Vec3 vi = integ.evalVelocity(xyz(f.v[i]), f.lastAcceleration(i));
                const Vec3 a = terms.viscosityAccel(i, xyz(f.xEval[i]), vi, f.rho[i], lanes);
                if (lanes.leader()) f.aOther[i] = toVec4(xyz(f.aOther[i]) + a);
            });
    });
}

// Pressure acceleration from the current p: a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij
// plus the model's term. WCSPH divides by the particles' densities; PCISPH by rho0^2, as in
// its derivation of delta [Solenthaler & Pajarola 2009, eq. 5] (and in SPlisHSPlasH).
// A wall's P' with the `neighbours` consumer pushes through particle j on its neighbours only
// (method.md, eq. 20): p_j + P'_j in the j-term, p_i alone in the i-term.
template <class Terms>
void computePressureForces(const PassContext& ctx, const Terms& terms, const float* dens,
                           const float* pushThrough) {
    const FluidView f = ctx.f;
    const FluidNeighbors neighbors = ctx.neighbors();
    const float m = f.mass, rho0 = ctx.restDensity;
    float* term = f.pressureTerm;
    // The j-term once per particle rather than once per pair (a division each).
    parallelFor(
        ctx.backend, "pressure_term", f.n, SPH_LAMBDA(int j) {
            const float rhoj = dens ? dens[j] : rho0;
            const float pj = pushThrough ? f.p[j] + maxOf(pushThrough[j], 0.f) : f.p[j];
            term[j] = pj / (rhoj * rhoj);
        });
    parallelFor(
        ctx.backend, "pressure_force", f.n, SPH_LAMBDA(int i) {
            const Vec3 xi = xyz(f.xEval[i]);
            const float pi = f.p[i], rhoi = dens ? dens[i] : rho0;
            const float fi = pi / (rhoi * rhoi);
            Vec3 acc;
            neighbors.forEachWithGradient(i, xi, [&](int j, Vec3, float, const PairGradient& gradW) {
                acc -= gradW() * (m * (fi + term[j]));
            });
            f.aPressure[i] = toVec4(acc);  // the model's term follows in its own kernel
        });
    if (!terms.addsPressure()) return;
    parallelForSelected(
        ctx.backend, "pressure_force.wall", ctx.wallParticles, ctx.lanesFor(terms),
        SPH_LAMBDA(int i, Lanes lanes) {
            const float rhoi = dens ? dens[i] : rho0;
            const Vec3 a = terms.pressureAccel(i, xyz(f.xEval[i]), f.p[i], rhoi, dens, lanes);
            if (lanes.leader()) f.aPressure[i] = toVec4(xyz(f.aPressure[i]) + a);
        });
}

#define ORILLA_INSTANTIATE(T)                                                                      \
    template void computeNonPressureForces<T>(const PassContext&, const T&, const NonPressureParams&); \
    template void computePressureForces<T>(const PassContext&, const T&, const float*, const float*);
ORILLA_FOR_EACH_BOUNDARY_TERMS(ORILLA_INSTANTIATE)
#undef ORILLA_INSTANTIATE

}  // namespace orilla
