// The pressure solvers (wcsph.*, pcisph.*): what they get from a boundary model's wall fields and
// what they report to the step.
#pragma once

#include "sim/solver/pass_context.h"

namespace orilla {

// The wall fields of the last step as the solve consumes them (WallCoupling; docs/method.md,
// eqs. 20 and 22). Null where the model's coupling does not use them.
struct WallInputs {
    const float* seed = nullptr;            // P' added to (increment) or replacing (replace) p
    bool replace = false;                   // seed replaces the particle's pressure
    const float* pushThrough = nullptr;     // P' through particle j on its neighbours (neighbours)
    const float* carriedDensity = nullptr;  // rho' starts the first PCISPH density evaluation
};

struct PressureSolveResult {
    int iterations = 1;     // 1 for WCSPH
    bool converged = true;  // PCISPH met eta within max_iterations
    float maxError = 0;     // max rho / rho0 - 1 of the solve (PCISPH; the rejection guard)
    double meanError = 0;   // PCISPH: the mean positive error of its last iteration (the guard)
};

}  // namespace orilla
