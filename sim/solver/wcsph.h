// The weakly compressible pressure solve: the Tait equation of state, then the pressure forces.
#pragma once

#include "sim/solver/pressure_solve.h"

namespace orilla {

struct WcsphParams {
    float gamma = 7, soundSpeed = 0;
    bool clampNegative = true;
};

// f.p from f.rho and f.aPressure from f.p (one "iteration"; maxError is left to the guard).
template <class Terms>
PressureSolveResult solveWcsph(const PassContext& ctx, const Terms& terms, const WcsphParams& params,
                               const WallInputs& wall);

}  // namespace orilla
