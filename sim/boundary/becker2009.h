// Becker, Tessendorf & Teschner 2009, "Direct forcing for Lagrangian rigid-fluid coupling" (IEEE
// TVCG 15(3):493-503): the walls add nothing to the fluid's forces; after the fluid step a
// predictor-corrector on velocity and position (direct forcing) moves every particle that ends
// closer than the contact distance d_c = R_f to a wall plane back to d_c and replaces its
// approaching normal velocity by -eps v_n and its tangential velocity by c_slip v_t, for up to
// max_iter detection passes (Becker2009Model::finish, becker2009.cpp). The near-wall density is
// the fluid sum divided by the kernel's fluid fraction gamma (kernel_fraction, our default), or
// the published Shepard form sum_j m W_ij / sum_j (m / rho_j) W_ij with the last step's rho_j
// (shepard). docs/baselines.md, "Becker 2009", says how each part was reconstructed.
#pragma once

#include "sim/boundary/boundary_set.h"
#include "sim/boundary/wall_fraction.h"
#include "sim/fluid.h"
#include "sim/grid.h"
#include "sim/kernel.h"

namespace orilla {

struct Becker2009Terms {
    BeckerDensity mode = BeckerDensity::KernelFraction;
    bool solverContact = false;
    float restDensity = 1000;
    float mass = 0;
    float contact = 0;              // d_c: distance of a particle at contact from the surface
    float farFromWalls = 0;         // phi beyond which a particle sees no wall (the support radius)
    const Vec4* xEval = nullptr;
    const Vec4* fraction = nullptr; // kernel_fraction: per particle at xEval (grad gamma, gamma)
    const Vec4* plane = nullptr;    // per particle at xEval: (grad phi, phi) of the nearest surface
    const float* lastDensity = nullptr;  // shepard: the last step's rho_j (< 0: none yet)
    GridView grid;                  // shepard: the fluid on xEval
    CubicSpline kernel;

    SPH_HOST_DEVICE bool nearWall(int i) const { return plane[i].w < farFromWalls; }
    // No term at xEval: the density is the fluid's sum and no wall force (see Akinci2012Terms).
    SPH_HOST_DEVICE bool wallFreeAtEval(int i) const { return !nearWall(i); }
    // nearWall is the plane at xEval: a particle without one has no term at any position.
    static constexpr bool kWallFreeAtEveryPosition = true;
    // One thread per particle in the wall kernels (lanes.h): its one walk, the Shepard sum, is
    // left whole.
    bool sharesWallWalks() const { return false; }
    // gamma at x, floored so that a particle deep in a 3-D corner (gamma ~ 1/8) stays bounded.
    SPH_HOST_DEVICE float gammaAt(int i, Vec3 x) const {
        return linearisedFraction(fraction[i], xyz(xEval[i]), x, 0.1f);
    }
    SPH_HOST_DEVICE float density(int i, Vec3 x, float fluidSum, const Vec4* at, Lanes = {}) const {
        if (!nearWall(i)) return fluidSum;
        if (mode == BeckerDensity::KernelFraction) return fluidSum / gammaAt(i, x);
        // Becker et al. 2009, eq. 2 (as a public implementation uses it): the Shepard-normalised
        // sum, a weighted mean of the neighbours' last densities.
        float volume = 0;
        grid.forEachNeighbor(x, kernel.supportRadius2, at, [&](int j, Vec3, float r2) {
            const float rj = lastDensity[j] > 0.f ? lastDensity[j] : restDensity;
            volume += mass / rj * kernel.W(sqrtf(r2));
        });
        return volume > 0.f ? fluidSum / volume : fluidSum;
    }
    // The PCISPH prediction of a particle is held at contact, as the direct forcing will hold it
    // (solver_contact): without it the solver lets a first-layer particle sink into the wall.
    SPH_HOST_DEVICE Vec3 predictedPosition(int i, Vec3 xp) const {
        if (!solverContact || !nearWall(i)) return xp;
        return holdAtContact(plane[i], xyz(xEval[i]), xp, contact);
    }
    // The walls add no force: "Becker neglects some dynamic forces, such as viscosity, at the
    // wall" (the Perea-Cordero paper, §2); the direct forcing after the step is the whole wall.
    SPH_HOST_DEVICE Vec3 pressureAccel(int, Vec3, float, float, const float*, Lanes = {}) const {
        return Vec3{};
    }
    SPH_HOST_DEVICE Vec3 viscosityAccel(int, Vec3, Vec3, float, Lanes = {}) const { return Vec3{}; }
    bool addsPressure() const { return false; }
    bool addsViscosity() const { return false; }
};

// One plane of the direct forcing: its unit normal into the fluid, the signed distance of the
// reference point, and the wall's velocity.
struct ContactPlane {
    Vec3 n;
    float phi = 0;
    Vec3 velocity;
};

// Calls visit(ContactPlane) for every wall plane within `far` of the reference point p: each
// present face of a container box, the tangent plane of an obstacle box or a mesh (Becker's
// per-surface planes; the analytic geometry stands for the samples' plane fit of baselines.md).
template <class Visit>
SPH_HOST_DEVICE void forEachContactPlane(const SurfaceList& surfaces, Vec3 p, float far, float e,
                                         bool flat, Visit&& visit) {
    for (int s = 0; s < surfaces.count; ++s) {
        const Surface& item = surfaces.items[s];
        if (item.kind == 0 && item.inside) {
            item.forEachWallFace(p, [&](float phi, Vec3 n) {
                if (phi < far) visit(ContactPlane{n, phi, item.velocityAt(p - n * phi)});
            });
            continue;
        }
        const float phi = item.signedDistance(p);
        if (!(phi < far)) continue;
        const Vec3 n = item.unitNormal(p, e, flat);
        if (length2(n) > 0.f) visit(ContactPlane{n, phi, item.velocityAt(p - n * phi)});
    }
}

}  // namespace orilla
