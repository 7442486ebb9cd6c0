#include "sim/solver/statistics.h"

#include "sim/core/parallel.h"
#include "sim/simulation.h"

namespace orilla {

namespace {

// The reductions of measureEndState(). At namespace scope: nvcc's extended lambdas may not use a
// type local to a function in their parameter or return types.
struct StatsSum {
    double densityErrorSum = 0, kinetic = 0;
    float densityErrorMax = -kHuge, speedMax = 0;
    float nearWallErrorMax = 0, bulkErrorMax = 0;  // max(rho/rho0 - 1, 0) within / beyond 2 dp of a wall
    long long penetrating = 0, lost = 0, nonFinite = 0, pairs = 0, overlapping = 0;
    float minPhi = kHuge;  // the smallest phi >= 0 (the first layer's distance)
};

struct LayerSum {
    long long count = 0;
    double phi = 0;
};

// Both reductions' values, where the backend's kernels write them (kEndStateScratchBytes).
struct EndStateSums {
    StatsSum stats;
    LayerSum layer;
};
static_assert(sizeof(EndStateSums) <= kEndStateScratchBytes, "kEndStateScratchBytes too small");

}  // namespace

EndStateTotals measureEndState(const PassContext& ctx, const EndStateParams& params, float* phiOf,
                               void* scratch, StepStats& stats) {
    const FluidView f = ctx.f;
    const float rho0 = ctx.restDensity, m = f.mass, h = ctx.kernel.smoothingLength, dt = ctx.integ.dt;
    const float rf = params.particleRadius;
    const SurfaceList surfaces = params.surfaces;
    const Box dom = params.domain;
    const bool flat = params.flat;
    // phi of every particle, kept for the first-layer pass below (a mesh's distance is a BVH
    // query: evaluate it once).
    const float nearWall = params.nearWall;
    EndStateSums* sums = static_cast<EndStateSums*>(scratch);
    reduceInto(
        ctx.backend, "stats", f.n, StatsSum{},
        SPH_LAMBDA(int i) {
            StatsSum a;
            const Vec3 x = xyz(f.x[i]), v = xyz(f.v[i]);
            const float e = f.rho[i] / rho0 - 1.f;
            a.densityErrorSum = e > 0.f ? e : 0.f;
            a.densityErrorMax = e;
            const float s2 = length2(v);
            a.kinetic = 0.5 * m * s2;
            a.speedMax = sqrtf(s2);
            if (!isFinite(x) || !isFinite(v)) a.nonFinite = 1;
            if (surfaces.count) {
                const float phi = surfaces.signedDistance(x);
                phiOf[i] = phi;
                if (phi < 0.f) a.penetrating = 1;
                if (phi < rf) a.overlapping = 1;
                if (phi >= 0.f) a.minPhi = phi;
                const float compression = e > 0.f ? e : 0.f;
                if (phi < nearWall) a.nearWallErrorMax = compression;
                else a.bulkErrorMax = compression;
            }
            const bool outside = x.x < dom.min.x || x.x > dom.max.x || x.z < dom.min.z ||
                                 x.z > dom.max.z || (!flat && (x.y < dom.min.y || x.y > dom.max.y));
            if (outside) a.lost = 1;
            a.pairs = f.neighbours[i];
            return a;
        },
        SPH_LAMBDA(StatsSum a, StatsSum b) {
            StatsSum c;
            c.densityErrorSum = a.densityErrorSum + b.densityErrorSum;
            c.kinetic = a.kinetic + b.kinetic;
            c.densityErrorMax = maxOf(a.densityErrorMax, b.densityErrorMax);
            c.nearWallErrorMax = maxOf(a.nearWallErrorMax, b.nearWallErrorMax);
            c.bulkErrorMax = maxOf(a.bulkErrorMax, b.bulkErrorMax);
            c.speedMax = maxOf(a.speedMax, b.speedMax);
            c.penetrating = a.penetrating + b.penetrating;
            c.overlapping = a.overlapping + b.overlapping;
            c.minPhi = minOf(a.minPhi, b.minPhi);
            c.lost = a.lost + b.lost;
            c.nonFinite = a.nonFinite + b.nonFinite;
            c.pairs = a.pairs + b.pairs;
            return c;
        },
        &sums->stats);
    // The first fluid layer: the particles within R_f of the closest one's distance to a surface
    // (docs/method.md, "What to measure", separation); its mean phi in units of R_f. Its kernel
    // reads that distance where the first reduction left it: no read-back between the two.
    if (surfaces.count) {
        reduceInto(
            ctx.backend, "stats.first_layer", f.n, LayerSum{},
            SPH_LAMBDA(int i) {
                const float minPhi = sums->stats.minPhi;
                const float phi = phiOf[i];
                LayerSum l;
                if (minPhi < kHuge && phi >= 0.f && phi < minPhi + rf) l.count = 1, l.phi = phi / rf;
                return l;
            },
            SPH_LAMBDA(LayerSum a, LayerSum b) { return LayerSum{a.count + b.count, a.phi + b.phi}; },
            &sums->layer);
    }
    EndStateSums host;
    memory::copyToHost(ctx.backend, &host, sums, sizeof(EndStateSums));
    const StatsSum& acc = host.stats;
    stats.densityErrorMean = acc.densityErrorSum / f.n;
    stats.densityErrorMax = acc.densityErrorMax;
    stats.densityErrorMaxNearWall = acc.nearWallErrorMax;
    stats.densityErrorMaxBulk = acc.bulkErrorMax;
    stats.kineticEnergy = acc.kinetic;
    stats.speedMax = acc.speedMax;
    stats.cflMax = acc.speedMax * dt / h;
    stats.penetrating = static_cast<long>(acc.penetrating);
    stats.overlapping = static_cast<long>(acc.overlapping);
    stats.firstLayerGap = 0;
    if (surfaces.count && acc.minPhi < kHuge && host.layer.count)
        stats.firstLayerGap = host.layer.phi / host.layer.count;
    stats.lost = static_cast<long>(acc.lost);
    return EndStateTotals{f.n, acc.nonFinite, acc.lost, acc.pairs, acc.speedMax};
}

}  // namespace orilla
