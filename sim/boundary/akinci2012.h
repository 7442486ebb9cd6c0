// Akinci et al. 2012, "Versatile rigid-fluid coupling for incompressible SPH" (ACM TOG 31(4):62),
// as checked against SPlisHSPlasH (docs/method.md, "Akinci 2012"): one layer of samples with
// volume V_k = 1 / sum_l W_kl, density rho0 V_k W_ik, pressure force with the mirrored pressure
// p_i, and the artificial-viscosity boundary friction sigma.
#pragma once

#include "sim/boundary/boundary_set.h"
#include "sim/core/lanes.h"
#include "sim/kernel.h"

namespace orilla {

class IndexSelection;

struct Akinci2012Terms {
    BoundaryView wall;
    CubicSpline kernel;
    float restDensity = 1000;
    float friction = 0;    // sigma; 0 = free slip
    float soundSpeed = 0;  // c_s of the friction term
    float pressureFactor = 2;  // 2: mirrored p_k = p_i in the symmetric term; 1: the single term
    // Per fluid particle, from the model's prepare pass: a distance from its evaluation position
    // within which no sample lies (sampleClearance below), and those positions. A particle that
    // is farther than the support from every sample skips the walk over the sample grid, which
    // finds nothing there: the same sums, bit for bit, without the walk (null: always walk).
    const float* clearance = nullptr;
    const Vec4* xEval = nullptr;

    // No sample lies within the support of x, a position of fluid particle i (its evaluation
    // position or its PCISPH prediction): |x_k - x| >= clearance_i - |x - xEval_i|.
    SPH_HOST_DEVICE bool farFromSamples(int i, Vec3 x) const {
        if (!clearance) return false;
        const Vec3 d = x - xyz(xEval[i]);
        return clearance[i] > 1.0001f * kernel.supportRadius + sqrtf(dot(d, d));
    }

    // At its evaluation position particle i has no sample within the support: density adds
    // exactly 0 and both accelerations are 0 (the passes at xEval then skip it: IndexSelection).
    SPH_HOST_DEVICE bool wallFreeAtEval(int i) const { return farFromSamples(i, xyz(xEval[i])); }
    // A test of the position: a particle free at xEval may reach a sample at its prediction.
    static constexpr bool kWallFreeAtEveryPosition = false;
    // The wall terms are sample walks that lanes can share (lanes.h, search.wall_lanes).
    bool sharesWallWalks() const { return true; }

    // rho_i = sum_j m_j W_ij + sum_k rho0 V_k W_ik   [Akinci 2012, eq. 4]
    SPH_HOST_DEVICE float density(int i, Vec3 xi, float fluidSum, const Vec4*, Lanes lanes = {}) const {
        if (farFromSamples(i, xi)) return fluidSum;  // no sample within the support
        LaneSum<float> sum(lanes);
        wall.grid.forEachNeighborOnLanes(
            xi, kernel.supportRadius2, lanes,
            [&](int k, Vec3, float r2, int slot) { sum.at(slot) += wall.x[k].w * kernel.W(sqrtf(r2)); });
        return fluidSum + restDensity * sum.total();
    }

    // The walls' own pressure terms keep the PCISPH prediction in front of them.
    SPH_HOST_DEVICE Vec3 predictedPosition(int, Vec3 xp) const { return xp; }

    // Pressure mirroring [Akinci 2012, eq. 10]: the symmetric SPH pressure term
    // -sum_k rho0 V_k (p_i/rho_i^2 + p_k/rho_k^2) grad W_ik with p_k = p_i, rho_k = rho_i, i.e.
    // factor 2 (default, `mirrored`); `single` keeps one p_i/rho_i^2 as Akinci et al. 2012 print it.
    // docs/method.md gives the measured difference (floor-zone pressure 36 % high with `single`).
    SPH_HOST_DEVICE Vec3 pressureAccel(int i, Vec3 xi, float pi, float rhoi, const float*,
                                       Lanes lanes = {}) const {
        if (farFromSamples(i, xi)) return Vec3{};
        const float f = -pressureFactor * restDensity * pi / (rhoi * rhoi);
        LaneSum<Vec3> a(lanes);
        wall.grid.forEachNeighborOnLanes(xi, kernel.supportRadius2, lanes,
                                         [&](int k, Vec3 rik, float r2, int slot) {
                                             a.at(slot) += kernel.gradW(rik, sqrtf(r2)) * (f * wall.x[k].w);
                                         });
        return a.total();
    }

    // Boundary friction: Pi_ik = -nu min(v_ik . x_ik, 0) / (|x_ik|^2 + 0.01 h^2),
    // nu = sigma h c_s / (2 rho_i), a_i = -rho0 V_k Pi_ik grad W_ik   [Akinci 2012, eq. 11-12]
    SPH_HOST_DEVICE Vec3 viscosityAccel(int i, Vec3 xi, Vec3 vi, float rhoi, Lanes lanes = {}) const {
        if (friction <= 0.f || farFromSamples(i, xi)) return Vec3{};
        LaneSum<Vec3> a(lanes);
        const float h = kernel.smoothingLength;
        const float nu = friction * h * soundSpeed / (2.f * rhoi);
        wall.grid.forEachNeighborOnLanes(
            xi, kernel.supportRadius2, lanes, [&](int k, Vec3 rik, float r2, int slot) {
                // The wall's velocity at the sample: v + omega x r of its boundary (rigid_motion.h).
                const Vec3 vik = vi - wall.surfaces.items[wall.boundaryId[k]].velocityAt(xyz(wall.x[k]));
                const float vx = dot(vik, rik);
                if (vx >= 0.f) return;
                const float pi = -nu * vx / (r2 + 0.01f * h * h);
                a.at(slot) -= kernel.gradW(rik, sqrtf(r2)) * (restDensity * wall.x[k].w * pi);
            });
        return a.total();
    }
    bool addsPressure() const { return true; }
    bool addsViscosity() const { return friction > 0.f; }
};

// clearance[i] for the fluid particles at `positions`: the distance to the nearest sample, or
// the radius the walk certifies empty (1.5 support radii) when none is nearer. With
// samplesOnSurfaces (every boundary a box, its samples on its surfaces or behind them), a
// particle whose distance to the surfaces exceeds that radius gets it without the walk: no sample
// can be nearer than the surfaces.
// With `nearSurfaces` (the step's wall selection on) the surfaces' test is a pass of its own and
// the walk runs over the particles it leaves, selected into it; null: one pass over all.
void sampleClearance(Backend backend, const BoundaryView& wall, const Vec4* positions, int n,
                     float supportRadius, float* clearance, bool samplesOnSurfaces = false,
                     IndexSelection* nearSurfaces = nullptr);

// V_k = 1 / sum_l W(x_k - x_l) over all samples, k included [Akinci 2012, eq. 2], stored in the
// samples' w (BoundaryView::x[k].w).
void storeSampleVolumes(Backend backend, BoundarySet& boundary, const CubicSpline& kernel);

}  // namespace orilla
