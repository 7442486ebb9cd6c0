#include "sim/solver/wcsph.h"

#include "sim/boundary/boundary_model.h"
#include "sim/core/parallel.h"
#include "sim/solver/forces.h"

namespace orilla {

namespace {
// Tait equation of state [Monaghan 1994; Becker & Teschner 2007]: p = B((rho/rho0)^gamma - 1),
// B = c0^2 rho0 / gamma.
SPH_INLINE float taitPressure(float rho, float rho0, float B, float gamma, bool clampNegative) {
    const float p = B * (powf(rho / rho0, gamma) - 1.f);
    return clampNegative ? maxOf(p, 0.f) : p;
}
}  // namespace

template <class Terms>
PressureSolveResult solveWcsph(const PassContext& ctx, const Terms& terms, const WcsphParams& params,
                               const WallInputs& wall) {
    const FluidView f = ctx.f;
    const float rho0 = ctx.restDensity, c0 = params.soundSpeed;
    const float gamma = params.gamma, B = c0 * c0 * rho0 / gamma;
    const bool clampP = params.clampNegative;
    const float* wallSeed = wall.seed;
    const bool replaceP = wall.replace;
    ctx.timed("pressure", [&] {
        parallelFor(ctx.backend, "eos", f.n, SPH_LAMBDA(int i) {
            float p = taitPressure(f.rho[i], rho0, B, gamma, clampP);
            if (wallSeed && wallSeed[i] >= 0.f) p = replaceP ? wallSeed[i] : p + wallSeed[i];
            f.p[i] = p;
        });
        computePressureForces(ctx, terms, f.rho, wall.pushThrough);
    });
    return PressureSolveResult{};
}

#define ORILLA_INSTANTIATE(T)                                                                      \
    template PressureSolveResult solveWcsph<T>(const PassContext&, const T&, const WcsphParams&,    \
                                               const WallInputs&);
ORILLA_FOR_EACH_BOUNDARY_TERMS(ORILLA_INSTANTIATE)
#undef ORILLA_INSTANTIATE

}  // namespace orilla
