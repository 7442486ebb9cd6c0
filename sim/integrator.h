// Time integrators, as the four formulas a step needs. One force evaluation per step:
//  - symplectic Euler: forces at (x_n, v_n); v_{n+1} = v_n + dt a, x_{n+1} = x_n + dt v_{n+1}.
//  - Modak & Sotelino 2002, "the generalized method" (Adv. Eng. Software 33:565; docs/method.md,
//    "Time integration"): forces at the beta-weighted predicted state
//    x~ = x_n + b1 dt v_n + b2 dt^2/2 a_n, v~ = v_n + b1 dt a_n
//    (a_n = the previous step's acceleration), alpha = F(x~, v~) / (b0 m), then
//    v_{n+1} = v_n + dt alpha, x_{n+1} = x_n + dt v_n + dt^2/2 alpha. For linear problems this is
//    Newmark with gamma = b1, beta_N = b2/2: first order, dissipative (docs/method.md).
//    With PCISPH (`implicitPressure`) the pressure acceleration enters the position as dt^2 a_p,
//    as in the symplectic update PCISPH's correction is derived for: with dt^2/2 a_p the velocity
//    kick dt a_p is twice the displacement rate the correction asked for, and a resting tank
//    diverged in 29 steps (measured; docs/method.md).
#pragma once

#include "sim/core/vec.h"

namespace orilla {

struct Integrator {
    bool modakSotelino = false;
    bool implicitPressure = false;  // PCISPH: the pressure is a correction, not a force of the state
    float beta0 = 1, beta1 = 0.757f, beta2 = 1.101f;
    float dt = 0;

    SPH_HOST_DEVICE Vec3 evalPosition(Vec3 x, Vec3 v, Vec3 a) const {
        if (!modakSotelino) return x;
        return x + v * (beta1 * dt) + a * (0.5f * beta2 * dt * dt);
    }
    SPH_HOST_DEVICE Vec3 evalVelocity(Vec3 v, Vec3 a) const {
        if (!modakSotelino) return v;
        return v + a * (beta1 * dt);
    }
    // The acceleration the update uses, from the evaluated force per unit mass.
    SPH_HOST_DEVICE Vec3 alpha(Vec3 forcePerMass) const {
        return modakSotelino ? forcePerMass / beta0 : forcePerMass;
    }
    SPH_HOST_DEVICE Vec3 endVelocity(Vec3 v, Vec3 alpha) const { return v + alpha * dt; }
    // x_{n+1} from the non-pressure and the pressure parts of alpha.
    SPH_HOST_DEVICE Vec3 endPosition(Vec3 x, Vec3 v, Vec3 alphaOther, Vec3 alphaPressure) const {
        if (!modakSotelino) return x + (v + (alphaOther + alphaPressure) * dt) * dt;
        const float wp = implicitPressure ? 1.f : 0.5f;
        return x + v * dt + alphaOther * (0.5f * dt * dt) + alphaPressure * (wp * dt * dt);
    }
    // d x_{n+1} / d (dt v_{n+1}) when a wall changes the end velocity after the step: 1 for
    // symplectic Euler; for Modak-Sotelino x_{n+1} = x_n + dt v_n + dt^2/2 alpha with
    // alpha = (v_{n+1} - v_n)/dt, so a change dv of the end velocity moves the end position by
    // dt dv / 2 (Perea-Cordero's position update).
    float restrictedVelocityGain() const { return modakSotelino ? 0.5f : 1.f; }
    // d x_{n+1} / d (pressure force per mass) in units of dt^2: PCISPH scales its delta by it.
    float pressureGain() const {
        if (!modakSotelino) return 1.f;
        return (implicitPressure ? 1.f : 0.5f) / beta0;
    }
};

}  // namespace orilla
