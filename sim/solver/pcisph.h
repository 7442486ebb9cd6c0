// Predictive-corrective incompressible SPH [Solenthaler & Pajarola 2009]: the pressure solve and
// its delta.
#pragma once

#include "sim/solver/pressure_solve.h"

namespace orilla {

struct PcisphParams {
    float delta = 0;    // DerivedParams::pcisphDeltaFactor / (gain dt^2)
    float eta = 0.01f;  // target on the mean positive density error
    float relaxation = 0.5f;
    int minIterations = 3, maxIterations = 100;
    float keep = 0;  // 1 - the step rejection's scale: the compression a shortened step keeps
    bool clampNegative = true;
    // search.list_predicted_density: the predicted density sums over the neighbour list's pairs
    // (within the support at the evaluation positions), distances at the prediction.
    bool listNeighbours = false;
};

// f.p and f.aPressure such that the predicted density error meets eta (f.xPred, f.rhoPred: the
// last prediction).
template <class Terms>
PressureSolveResult solvePcisph(const PassContext& ctx, const Terms& terms, const PcisphParams& params,
                                const WallInputs& wall);

// PCISPH's delta for a full neighbourhood on the initial lattice, times gain dt^2 [Solenthaler &
// Pajarola 2009, eq. 8].
float pcisphDeltaFactor(const CubicSpline& k, float spacing, int dimension, float mass, float rho0);

}  // namespace orilla
