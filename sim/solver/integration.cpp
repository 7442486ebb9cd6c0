#include "sim/solver/integration.h"

#include <sstream>

#include "sim/core/parallel.h"

namespace orilla {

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

std::string rejectionReason(const PassContext& ctx, const PressureSolveResult& solve, const StepGuards& g) {
    const FluidView f = ctx.f;
    const Integrator integ = ctx.integ;
    const float rho0 = ctx.restDensity, damp = g.damping, dt = integ.dt;
    const int n = f.n;
    float solveMaxError = solve.maxError;
    if (g.wcsph)
        solveMaxError = reduce(
            ctx.backend, "guard.density", n, -kHuge,
            SPH_LAMBDA(int i) { return f.rho[i] / rho0 - 1.f; },
            SPH_LAMBDA(float a, float b) { return maxOf(a, b); });
    const float vmax = reduce(
        ctx.backend, "guard.speed", n, 0.f,
        SPH_LAMBDA(int i) {
            const Vec3 acc = integ.alpha(xyz(f.aOther[i])) + integ.alpha(xyz(f.aPressure[i]));
            return length(integ.endVelocity(xyz(f.v[i]), acc) * damp);
        },
        SPH_LAMBDA(float a, float b) { return maxOf(a, b); });
    std::ostringstream why;
    const float cfl = vmax * dt / ctx.kernel.smoothingLength;
    // A solve that stalls just above eta is stuck on the slow mode of a uniform compression
    // (a uniform pressure pushes nowhere but at the free surface: the resting H/80 tank's mean
    // error falls from 1.0096 % to 1.0024 % in 100 iterations). time.unconverged_tolerance > 1
    // accepts such a solve; the default (1) rejects it, measured in docs/method.md, "Step rejection".
    if (!solve.converged && solve.meanError >= g.unconvergedLimit)
        why << "PCISPH did not converge in " << solve.iterations << " iterations (mean density error "
            << solve.meanError << ")";
    else if (!(solveMaxError <= g.maxDensityError))
        why << "density error " << solveMaxError << " above time.max_density_error";
    else if (!(cfl <= g.cflMax))
        why << "CFL number " << cfl << " above time.cfl_max";
    else if (!(vmax <= g.maxSpeed))
        why << "speed " << vmax << " m/s above limits.max_speed_factor c0";
    return why.str();
}

void integrate(const PassContext& ctx, float damp, bool flat, const RestrictionView* saveStart) {
    const FluidView f = ctx.f;
    const Integrator integ = ctx.integ;
    // With symplectic Euler r^n is xEval itself (FluidArrays::restrictionView): nothing to save.
    Vec4* saveX = saveStart && saveStart->startPosition != f.xEval ? saveStart->startPosition : nullptr;
    Vec4* saveV = saveStart ? saveStart->startVelocity : nullptr;
    ctx.timed("integrate", [&] {
        parallelFor(ctx.backend, "integrate", f.n, SPH_LAMBDA(int i) {
            const Vec3 x = xyz(f.x[i]), v = xyz(f.v[i]);
            const Vec3 other = integ.alpha(xyz(f.aOther[i])), pres = integ.alpha(xyz(f.aPressure[i]));
            // saveX lives in xPred's storage (Modak-Sotelino only) and saveV in aPressure's: each
            // particle reads its own aPressure above before writing its saveV.
            if (saveX) saveX[i] = f.x[i];
            if (saveV) saveV[i] = f.v[i];
            const Vec3 acc = other + pres;
            Vec3 vn = integ.endVelocity(v, acc) * damp;
            Vec3 xn = integ.endPosition(x, v, other, pres);
            if (flat) vn.y = xn.y = 0.f;
            f.x[i] = toVec4(xn);
            f.v[i] = toVec4(vn);
            if (f.a) f.a[i] = toVec4(acc);
        });
    });
}

// v_i += eps sum_j (m / rho_j) (v_j - v_i) W_ij, applied to v_{n+1} after the position update.
void smoothVelocitiesXsph(const PassContext& ctx, float eps, Vec4* out) {
    const FluidView f = ctx.f;
    const FluidNeighbors neighbors = ctx.neighbors();
    const CubicSpline k = ctx.kernel;
    const float m = f.mass;
    parallelFor(ctx.backend, "xsph", f.n, SPH_LAMBDA(int i) {
        const Vec3 vi = xyz(f.v[i]);
        Vec3 dv;
        neighbors.forEach(i, xyz(f.xEval[i]), [&](int j, Vec3, float r2) {
            dv += (xyz(f.v[j]) - vi) * (m / f.rho[j] * k.W(sqrtf(r2)));
        });
        out[i] = toVec4(vi + dv * eps);
    });
}

}  // namespace orilla
