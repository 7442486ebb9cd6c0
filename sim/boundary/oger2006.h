// Oger, Doring, Alessandrini & Ferrant 2006, "Two-dimensional SPH simulations of wedge water
// entries" (JCP 213:803-822): ghost (mirror) particles after Colagrossi & Landrini 2003. Nothing is
// stored on the wall: every fluid particle within the support of a wall plane is mirrored across
// it on the fly (ghost_fluid.h), with corner ghosts; the ghosts enter the density sum, the
// symmetric pressure term and Monaghan's artificial viscosity like ordinary neighbours. No
// velocity restriction and no safeguard for fast particles (docs/baselines.md, "Oger 2006").
#pragma once

#include "sim/boundary/ghost_fluid.h"

namespace orilla {

// kShapes: the walls the ghosts may meet (ghost_fluid.h); Oger2006BoxTerms where they are
// container boxes with exact planes.
template <WallShapes kShapes>
struct Oger2006TermsOf {
    GhostFluidOf<kShapes> ghosts;
    const Vec4* v = nullptr;    // the fluid's velocities (the ghosts' velocities mirror them)
    const float* rho = nullptr; // the fluid's densities at the evaluation state
    bool noSlip = false;        // slip: u_G = 2 U_w - u_j; free slip: the normal part reflected
    float alpha = 0;            // Monaghan alpha of the ghost pairs
    float soundSpeed = 0;

    // No wall plane within the support: no ghosts, so no term at all (see Akinci2012Terms).
    SPH_HOST_DEVICE bool wallFreeAtEval(int i) const { return ghosts.noPlanesNear(i); }
    // The planes are those at xEval: without any, the ghost sums are 0 at every position.
    static constexpr bool kWallFreeAtEveryPosition = true;
    // The wall terms are ghost walks that lanes can share (lanes.h, search.wall_lanes).
    bool sharesWallWalks() const { return true; }

    // rho_i = sum_j m W_ij + sum_G m W_iG
    SPH_HOST_DEVICE float density(int i, Vec3 xi, float fluidSum, const Vec4* at, Lanes lanes = {}) const {
        return fluidSum + ghosts.density(i, xi, at, lanes);
    }
    SPH_HOST_DEVICE Vec3 predictedPosition(int, Vec3 xp) const { return xp; }
    // -sum_G m (p_i/rho_i^2 + p_G/rho_G^2) grad W_iG, p_G = p_j + rho0 g.(x_G - x_j)
    SPH_HOST_DEVICE Vec3 pressureAccel(int i, Vec3 xi, float pi, float rhoi, const float* dens,
                                       Lanes lanes = {}) const {
        return ghosts.pressureAccel(i, xi, pi, rhoi, dens, lanes);
    }
    // Monaghan's artificial viscosity [Monaghan 1992, eq. 4.1] over the ghost pairs, the same
    // term the fluid pairs get (simulation.cpp, non_pressure), with the ghost's mirrored velocity.
    SPH_HOST_DEVICE Vec3 viscosityAccel(int i, Vec3 xi, Vec3 vi, float rhoi, Lanes lanes = {}) const {
        if (alpha <= 0.f) return Vec3{};
        LaneSum<Vec3> a(lanes);
        const float h = ghosts.kernel.smoothingLength, eps = 0.01f * h * h;
        ghosts.forEachGhost(
            i, xi, ghosts.xEval,
            [&](Vec3 g, int j, float r2, const WallPlanes& w, int mask, int slot) {
                const Vec3 rig = xi - g;
                const Vec3 vig = vi - w.reflectVelocity(xyz(v[j]), mask, noSlip);
                const float vr = dot(vig, rig);
                if (vr >= 0.f) return;
                const float mu = h * vr / (r2 + eps);
                const float pig = -alpha * soundSpeed * mu / (0.5f * (rhoi + rho[j]));
                a.at(slot) -= ghosts.kernel.gradW(rig, sqrtf(r2)) * (ghosts.mass * pig);
            },
            lanes);
        return a.total();
    }
    bool addsPressure() const { return true; }
    bool addsViscosity() const { return alpha > 0.f; }
};

using Oger2006Terms = Oger2006TermsOf<WallShapes::Any>;
using Oger2006BoxTerms = Oger2006TermsOf<WallShapes::ContainerBoxes>;

}  // namespace orilla
