// The values every part of a step derives from a scene, computed once (deriveParams) and handed
// to the solvers and the boundary models, so that none recomputes them from the scene's fields
// (and run.json records the same numbers the simulation used).
#pragma once

#include "sim/scene.h"

namespace orilla {

struct DerivedParams {
    float mass = 0, supportRadius = 0, smoothingLength = 0, soundSpeed = 0, referenceHeight = 0;
    float particleRadius = 0;  // R_f = spacing / 2
    float boundarySpacing = 0;
    float boundarySampleOffset = 0;  // set once the boundary model is known
    float pcisphDeltaFactor = 0;     // delta * gain * dt^2 (PCISPH)
    // d r_{n+1} / d (dt v_{n+1}) for a velocity changed after the step (a wall's restriction):
    // Integrator::restrictedVelocityGain().
    float positionGain = 1;
    float fillClearance = 0;  // no fluid particle is created closer than this to a wall (set with the model)
    Box domain;
};

// Everything but the sample offset and the fill clearance, which depend on the boundary model.
DerivedParams deriveParams(const SceneDesc& scene);

}  // namespace orilla
