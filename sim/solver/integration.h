// The end of a step's solve: the rejection guards, the integration of the end state and the XSPH
// velocity smoothing (docs/method.md, "Time step" and "Step rejection").
#pragma once

#include <string>

#include "sim/scene.h"
#include "sim/solver/pressure_solve.h"

namespace orilla {

// The scene's integrator for a step of dt (sim/integrator.h).
Integrator makeIntegrator(const SceneDesc& scene, float dt);

struct StepGuards {
    bool wcsph = false;         // the solve reports no density error: the guard measures it
    float maxDensityError = 0;  // time.max_density_error
    float cflMax = 0;           // time.cfl_max
    double unconvergedLimit = 0;  // time.unconverged_tolerance * eta: an unconverged solve at or
                                  // above this mean error fails (at 1: every unconverged solve)
    double maxSpeed = 0;        // limits.max_speed_factor * c0 (in double, as compared)
    float damping = 1;          // the settling phase's velocity factor of this step
};

// Why the step fails a rejection guard before anything is written ("" when it passes): the solve
// converged, its density error did not explode, and the end velocity keeps the CFL number and
// the speed below their limits.
std::string rejectionReason(const PassContext& ctx, const PressureSolveResult& solve,
                            const StepGuards& guards);

// x, v, a <- the end state of the step (v damped by `damping`; y = 0 in 2-D). With a restriction
// view (a restricting boundary model) r^n and v^n are saved into it first.
void integrate(const PassContext& ctx, float damping, bool flat, const RestrictionView* saveStart);

// XSPH velocity smoothing of v_{n+1} into out [Monaghan 1989; Macklin & Mueller 2013, eq. 17].
void smoothVelocitiesXsph(const PassContext& ctx, float epsilon, Vec4* out);

}  // namespace orilla
