// The force passes of a step: the non-pressure accelerations (gravity, viscosity) and the pressure
// acceleration from the current p, which both pressure solvers call.
#pragma once

#include "sim/solver/pass_context.h"

namespace orilla {

struct NonPressureParams {
    Vec3 gravity;
    bool artificialViscosity = false;  // fluid.viscosity = artificial
    float viscosityAlpha = 0;          // Monaghan's alpha
    float soundSpeed = 0;              // c0
};

// f.aOther at (xEval, vEval): gravity, Monaghan's artificial viscosity and the model's viscosity.
template <class Terms>
void computeNonPressureForces(const PassContext& ctx, const Terms& terms, const NonPressureParams& params);

// f.aPressure from f.p: the symmetric pressure gradient plus the model's term. densities: the
// particles' (WCSPH), or null for rho0 (PCISPH). pushThrough: a wall's P' added to p_j in the
// j-term (Perea-Cordero's `neighbours` consumer), or null.
template <class Terms>
void computePressureForces(const PassContext& ctx, const Terms& terms, const float* densities,
                           const float* pushThrough);

}  // namespace orilla
