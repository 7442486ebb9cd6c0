// The Akinci 2012 model's host side: per-sample volumes once, then only kernel terms.
#include "sim/boundary/akinci2012.h"

#include "sim/boundary/boundary_model.h"
#include <algorithm>
#include <cmath>

#include "sim/core/parallel.h"
#include "sim/core/select.h"

namespace orilla {

namespace {

class Akinci2012Model : public BoundaryModel {
public:
    Akinci2012Model(const Akinci2012Params& params, float restDensity, float soundSpeed,
                    bool samplesOnSurfaces)
        : m_params(params),
          m_restDensity(restDensity),
          m_soundSpeed(soundSpeed),
          m_samplesOnSurfaces(samplesOnSurfaces) {}
    const char* name() const override { return "akinci2012"; }
    // Samples on the surface, as in SPlisHSPlasH.
    float defaultSampleOffset(float) const override { return 0.f; }

    void initialize(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) override {
        storeSampleVolumes(backend, boundary, kernel);
        m_supportRadius = kernel.supportRadius;
        m_clearance.setBackend(backend);
        m_nearSurfaces = IndexSelection(backend);
    }
    // V_k over the samples of all boundaries where they are now [Akinci 2012, eq. 2]: with the
    // volumes of the start, a floor under a piston kept the small volumes of the samples the
    // piston's overlapped, and the water fell through the floor where the piston had stood
    // (docs/bodies.md).
    void boundaryMoved(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) override {
        storeSampleVolumes(backend, boundary, kernel);
    }

    // Solves F_1 + B(d) = F_bulk for d by bisection, on the initial lattice and a flat sheet of
    // samples: F_1 is the fluid sum of a first-layer particle (its half space, own row included),
    // F_bulk the full-lattice sum, B(d) = sum_k V_k W at distance d with V_k = 1 / sum_l W_kl.
    float restDistance(const CubicSpline& k, const DerivedParams& derived, float spacing,
                       int dimension) const override {
        const float sampleSpacing = derived.boundarySpacing;
        const int r = static_cast<int>(std::ceil(k.supportRadius / std::min(spacing, sampleSpacing))) + 1;
        const int ry = dimension == 3 ? r : 0;
        double bulk = 0, first = 0;
        for (int iz = -r; iz <= r; ++iz)
            for (int iy = -ry; iy <= ry; ++iy)
                for (int ix = -r; ix <= r; ++ix) {
                    const float w = k.W(length(Vec3{float(ix), float(iy), float(iz)} * spacing));
                    bulk += w;
                    if (iz >= 0) first += w;
                }
        auto sheetSum = [&](float d) {
            double s = 0;
            for (int iy = -ry; iy <= ry; ++iy)
                for (int ix = -r; ix <= r; ++ix)
                    s += k.W(length(Vec3{ix * sampleSpacing, iy * sampleSpacing, d}));
            return s;
        };
        const double volume = 1.0 / sheetSum(0.f);  // V_k of a sample inside the sheet
        const double cell = dimension == 3 ? double(spacing) * spacing * spacing : double(spacing) * spacing;
        const double deficit = (bulk - first) * cell;  // what the wall must supply, in units of rho0
        float lo = 0, hi = k.supportRadius;
        for (int it = 0; it < 60; ++it) {
            const float mid = 0.5f * (lo + hi);
            (volume * sheetSum(mid) > deficit ? lo : hi) = mid;
        }
        return 0.5f * (lo + hi);
    }

    // The fluid particles' clearance from the samples, on the evaluation state of this step.
    void prepare(Backend backend, const FluidView& fluid, const GridView&,
                 const BoundaryView& wall) override {
        m_clearance.resize(fluid.n);  // allocates once (the backend is set in initialize)
        sampleClearance(backend, wall, fluid.xEval, fluid.n, m_supportRadius, m_clearance.data(), m_samplesOnSurfaces,
                        m_selectWalls ? &m_nearSurfaces : nullptr);
        m_xEval = fluid.xEval;
    }

    BoundaryTerms terms(const BoundaryView& wall, const CubicSpline& kernel) const override {
        Akinci2012Terms t{wall,          kernel,
                          m_restDensity, m_params.viscosity,
                          m_soundSpeed,  m_params.pressure == AkinciPressure::Single ? 1.f : 2.f};
        if (m_clearance.size()) {
            t.clearance = m_clearance.data();
            t.xEval = m_xEval;
        }
        return t;
    }

private:
    Akinci2012Params m_params;
    float m_restDensity, m_soundSpeed;
    bool m_samplesOnSurfaces;  // sampleClearance's shortcut applies
    float m_supportRadius = 0;
    Buffer<float> m_clearance;
    IndexSelection m_nearSurfaces;  // sampleClearance's walkers
    const Vec4* m_xEval = nullptr;
};

// The distance from p to the nearest sample, or `certified` where none is nearer: the walk covers
// the cells of the cube of half-edge certified around p, and every sample outside them lies
// farther. The same value on any grid (a min over the same samples, in any order).
SPH_INLINE float walkedClearance(const GridView& grid, Vec3 p, float certified) {
    float nearest2 = certified * certified;
    const Vec4* samples = grid.positions;  // the samples in the grid's order
    const Vec3 c{certified, certified, certified};
    grid.forEachRangeInBox(p - c, p + c, [&](int b, int e) {
        for (int k = b; k < e; ++k) nearest2 = minOf(nearest2, length2(p - xyz(samples[k])));
    });
    return sqrtf(nearest2);
}
}  // namespace

void sampleClearance(Backend backend, const BoundaryView& wall, const Vec4* positions, int n,
                     float supportRadius, float* clearance, bool samplesOnSurfaces, IndexSelection* nearSurfaces) {
    const GridView grid = wall.grid;
    // 1.5 supports: farFromSamples (akinci2012.h) needs 1.0001 supports plus a step's
    // displacement, so this leaves room for half a support of it. It is the radius the walk one
    // cell beyond the 125-cell walk certified before the samples had cells of their own; the box
    // covers 7 half-support cells an axis, or 4 of the support.
    const float certified = 1.5f * supportRadius;
    const float none = sqrtf(certified * certified);  // what the walk finds with nothing nearer
    const SurfaceList surfaces = wall.surfaces;
    // The shortcut's margin keeps the surfaces' rounding (the samples are placed by their own
    // transform) from ever giving a particle the certified radius that a walk would not.
    const float beyond = certified * 1.001f + 1e-6f;
    if (!nearSurfaces) {
        parallelFor(
            backend, "akinci.clearance", n, SPH_LAMBDA(int i) {
                const Vec3 p = xyz(positions[i]);
                const bool far = samplesOnSurfaces && surfaces.signedDistance(p) > beyond;
                clearance[i] = far ? none : walkedClearance(grid, p, certified);
            });
        return;
    }
    // With a selection: the surfaces' distance in a pass of its own, then the walk over the
    // particles it leaves. In one kernel the two held 71 registers (the surfaces' code) at 26 %
    // occupancy on an H200 for the few particles near the walls that walk: 0.17 -> 0.10 ms of
    // the 1M step (docs/BENCHMARKS.md). The same values: a min over the same samples.
    parallelFor(
        backend, "akinci.clearance_surfaces", n, SPH_LAMBDA(int i) {
            const bool far = samplesOnSurfaces && surfaces.signedDistance(xyz(positions[i])) > beyond;
            clearance[i] = far ? none : -1.f;
        });
    const IndexList walkers = nearSurfaces->select(
        "akinci.clearance_near", n, SPH_LAMBDA(int i) { return clearance[i] < 0.f; });
    parallelForSelected(
        backend, "akinci.clearance", walkers,
        SPH_LAMBDA(int i) { clearance[i] = walkedClearance(grid, xyz(positions[i]), certified); });
}

void storeSampleVolumes(Backend backend, BoundarySet& boundary, const CubicSpline& kernel) {
    const BoundaryView wall = boundary.view();
    const CubicSpline k = kernel;
    Buffer<float> volume(backend, wall.n);
    float* vol = volume.data();
    parallelFor(backend, "akinci.volume", wall.n, SPH_LAMBDA(int i) {
        float sum = 0;
        wall.grid.forEachNeighbor(xyz(wall.x[i]), k.supportRadius2,
                                  [&](int, Vec3, float r2) { sum += k.W(sqrtf(r2)); });
        vol[i] = 1.f / sum;
    });
    Vec4* x = boundary.positions().data();
    parallelFor(backend, "akinci.store_volume", wall.n, SPH_LAMBDA(int i) { x[i].w = vol[i]; });
}

std::unique_ptr<BoundaryModel> makeAkinci2012(const SceneDesc& scene, const DerivedParams& derived) {
    // Box samples lie on the box's faces moved `offset` into the solid (BoundarySet); a mesh's
    // distance field is sampled, so it bounds nothing exactly.
    const bool samplesOnSurfaces = scene.boundary.sampleOffset.value_or(0.f) >= 0.f && wallsAreBoxes(scene);
    return std::make_unique<Akinci2012Model>(scene.boundary.akinci2012, scene.fluid.restDensity,
                                             derived.soundSpeed, samplesOnSurfaces);
}

}  // namespace orilla
