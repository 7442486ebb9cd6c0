#include "sim/solver/pcisph.h"

#include <cmath>

#include "sim/boundary/boundary_model.h"
#include "sim/core/parallel.h"
#include "sim/solver/forces.h"

namespace orilla {

// The density PCISPH drives particle i to. A step shortened by the step rejection (scale < 1)
// corrects the density error it starts with at the rate of a full step instead of all of it:
// PCISPH removes the whole error within any step, so at 1/16 of the step it drives the particles
// 16 times faster (the H/160 tank: 1.9 J -> 383 J of kinetic energy in five retried steps;
// docs/method.md, "Step rejection"). The target keeps (1 - scale) of the evaluation state's
// compression; a full step targets rho0, as published. (At namespace scope: nvcc refuses a local
// type captured by a device lambda.)
struct PcisphTarget {
    float rho0, keep;       // keep = 1 - scale
    const float* rhoEval;   // the density at the evaluation state
    SPH_HOST_DEVICE float at(int i) const {
        return keep > 0.f ? rho0 + keep * maxOf(rhoEval[i] - rho0, 0.f) : rho0;
    }
};

// The model's term of the predicted density and the pressure correction of particle i
// [Solenthaler & Pajarola 2009, Algorithm 1]: rho*_i (the fluid's share is in rhoPred), then
// p_i += relaxation * delta * (rho*_i - target).
template <class Terms>
struct PcisphCorrection {
    Terms terms;
    FluidView f;
    PcisphTarget target;
    const float* carriedDensity;  // density_restriction carry: rho' starts the first evaluation
    bool first, clampP;
    float relaxDelta;
    SPH_HOST_DEVICE void operator()(int i, Lanes lanes = {}) const {
        // Only the leader reads the fluid's share it will overwrite (the others' results are not kept).
        const float fluidSum = lanes.leader() ? f.rhoPred[i] : 0.f;
        const float rhoStar = terms.density(i, xyz(f.xPred[i]), fluidSum, f.xPred, lanes);
        if (lanes.leader()) update(i, rhoStar);  // the other lanes hold the same sum
    }
    // The correction from rho*_i (with the model's term).
    SPH_HOST_DEVICE void update(int i, float rhoStar) const {
        if (carriedDensity && first && carriedDensity[i] > 0.f) rhoStar = carriedDensity[i];
        f.rhoPred[i] = rhoStar;
        const float p = f.p[i] + relaxDelta * (rhoStar - target.at(i));
        f.p[i] = clampP ? maxOf(p, 0.f) : p;
    }
};

// The error reduction of an iteration (at namespace scope for nvcc's extended lambdas).
struct PcisphErrorSum {
    double positiveSum = 0;
    float maxError = -kHuge;
};

// PCISPH [Solenthaler & Pajarola 2009, Algorithm 1]: predict, correct p by
// relaxation * delta * error, until the mean positive density error is below eta (at least
// min, at most max iterations). The relaxation (0.5) is ours: docs/method.md.
template <class Terms>
PressureSolveResult solvePcisph(const PassContext& ctx, const Terms& terms, const PcisphParams& params,
                                const WallInputs& wall) {
    const FluidView f = ctx.f;
    const GridView grid = ctx.grid;
    const CubicSpline k = ctx.kernel;
    const Integrator integ = ctx.integ;
    const float m = f.mass, rho0 = ctx.restDensity;
    const int n = f.n;
    const float delta = params.delta, eta = params.eta, relax = params.relaxation;
    const int minIt = params.minIterations, maxIt = params.maxIterations;
    const bool clampP = params.clampNegative;
    const float* wallSeed = wall.seed;
    const float* carriedDensity = wall.carriedDensity;
    const PcisphTarget target{rho0, params.keep, f.rho};
    const IndexList near = ctx.wallParticles;
    const NeighborListView list = params.listNeighbours ? ctx.list : NeighborListView{};
    PressureSolveResult out;
    ctx.timed("pressure", [&] {
        if (wallSeed) {
            // The solve starts from the wall's P' where it has one, from 0 elsewhere.
            parallelFor(ctx.backend, "pcisph.init_wall", n, SPH_LAMBDA(int i) {
                f.p[i] = wallSeed[i] > 0.f ? wallSeed[i] : 0.f;
            });
            computePressureForces(ctx, terms, nullptr, wall.pushThrough);
        } else {
            parallelFor(ctx.backend, "pcisph.init", n, SPH_LAMBDA(int i) {
                f.p[i] = 0.f;
                f.aPressure[i] = Vec4{};
            });
        }
        int iterations;
        out.converged = false;
        for (iterations = 1; iterations <= maxIt; ++iterations) {
            const bool first = iterations == 1;
            parallelFor(ctx.backend, "pcisph.predict", n, SPH_LAMBDA(int i) {
                f.xPred[i] = toVec4(terms.predictedPosition(
                    i, integ.endPosition(xyz(f.x[i]), xyz(f.v[i]), integ.alpha(xyz(f.aOther[i])),
                                         integ.alpha(xyz(f.aPressure[i])))));
            });
            const PcisphCorrection<Terms> correct{terms, f,      target,       carriedDensity,
                                                  first, clampP, relax * delta};
            parallelFor(
                ctx.backend, "pcisph.density", n, SPH_LAMBDA(int i) {
                    const Vec3 xp = xyz(f.xPred[i]);
                    float sum = 0;
                    auto add = [&](int j) {  // distances at the prediction
                        const float r2 = length2(xp - xyz(f.xPred[j]));
                        if (r2 < k.supportRadius2) sum += k.W(sqrtf(r2));
                    };
                    if (list.stored(i)) {
                        // The pairs within the support at xEval: the pairs that enter the support
                        // within the step are not summed (docs/method.md, "Neighbour lists").
                        const int* row = list.index + i * list.rowStride;
                        for (int s = 0; s < list.count[i]; ++s) add(row[s * list.slotStride]);
                    } else {
                        // Candidates from the evaluation-state grid.
                        grid.forEachCandidateRange(xyz(f.xEval[i]), [&](int b, int e) {
                            for (int j = b; j < e; ++j) add(j);
                        });
                    }
                    // The fluid's share; the model's term in its own kernel. A particle without
                    // a wall term anywhere in the step (kWallFreeAtEveryPosition) has rho* =
                    // the fluid's share, bit for bit what that kernel gives it (fluidSum + 0):
                    // its correction is made here, which saved a pass over every particle.
                    const float fluidSum = m * sum;
                    if (Terms::kWallFreeAtEveryPosition && correct.terms.wallFreeAtEval(i))
                        correct.update(i, fluidSum);
                    else
                        f.rhoPred[i] = fluidSum;
                });
            // The correction of the particles without a wall term at xEval where the term's test
            // is of the position (Akinci's clearance: whose term at the prediction is almost
            // always none), then of the selected ones, which walk the walls, in warps of their
            // own (IndexSelection): each particle once, the same operations.
            // Without a selection the second kernel runs over all and skips the first's, so each
            // particle gets the same lanes either way (search.wall_selection keeps the state).
            if (!Terms::kWallFreeAtEveryPosition)
                parallelFor(
                    ctx.backend, "pcisph.density_wall", n, SPH_LAMBDA(int i) {
                        if (!correct.terms.wallFreeAtEval(i)) return;
                        correct(i);
                    });
            parallelForSelected(
                ctx.backend, "pcisph.density_wall_near", near, ctx.lanesFor(terms),
                SPH_LAMBDA(int i, Lanes lanes) {
                    if (!near.index && correct.terms.wallFreeAtEval(i)) return;
                    correct(i, lanes);
                });
            // The error decides from min_iterations on, and the last iteration's is reported:
            // before that neither its reduction nor the host's wait for it is needed (each wait
            // leaves the GPU idle until the host has launched the next kernels).
            if (iterations < minIt && iterations < maxIt) {
                computePressureForces(ctx, terms, nullptr, wall.pushThrough);
                continue;
            }
            // The error comes back while the pressure forces run (the one read-back of an
            // iteration, asynchronous: reduceAsync).
            auto pendingError = reduceAsync(
                ctx.backend, "pcisph.error", n, PcisphErrorSum{},
                SPH_LAMBDA(int i) {
                    const float e = f.rhoPred[i] / target.at(i) - 1.f;
                    return PcisphErrorSum{e > 0.f ? double(e) : 0.0, e};
                },
                SPH_LAMBDA(PcisphErrorSum a, PcisphErrorSum b) {
                    return PcisphErrorSum{a.positiveSum + b.positiveSum, maxOf(a.maxError, b.maxError)};
                });
            computePressureForces(ctx, terms, nullptr, wall.pushThrough);
            const PcisphErrorSum err = pendingError.get();
            out.maxError = err.maxError;
            out.meanError = err.positiveSum / n;
            if (iterations >= minIt && err.positiveSum / n < eta) {
                out.converged = true;
                break;
            }
        }
        out.iterations = iterations > maxIt ? maxIt : iterations;
    });
    return out;
}

#define ORILLA_INSTANTIATE(T)                                                                      \
    template PressureSolveResult solvePcisph<T>(const PassContext&, const T&, const PcisphParams&,  \
                                                const WallInputs&);
ORILLA_FOR_EACH_BOUNDARY_TERMS(ORILLA_INSTANTIATE)
#undef ORILLA_INSTANTIATE

// delta = 1 / (dt^2 gain * 2 m^2/rho0^2 * (|sum grad W|^2 + sum |grad W|^2)); the dt^2 gain is
// divided out per step.
float pcisphDeltaFactor(const CubicSpline& k, float spacing, int dimension, float mass, float rho0) {
    const int r = static_cast<int>(std::ceil(k.supportRadius / spacing)) + 1;
    Vec3 sumGrad;
    double sumGrad2 = 0;
    for (int iz = -r; iz <= r; ++iz)
        for (int iy = (dimension == 3 ? -r : 0); iy <= (dimension == 3 ? r : 0); ++iy)
            for (int ix = -r; ix <= r; ++ix) {
                const Vec3 d{ix * spacing, iy * spacing, iz * spacing};
                const float dist = length(d);
                if (dist <= 0 || dist >= k.supportRadius) continue;
                const Vec3 g = k.gradW(d, dist);
                sumGrad += g;
                sumGrad2 += dot(g, g);
            }
    const double beta = 2.0 * double(mass) * mass / (double(rho0) * rho0);
    return static_cast<float>(1.0 / (beta * (dot(sumGrad, sumGrad) + sumGrad2)));
}

}  // namespace orilla
