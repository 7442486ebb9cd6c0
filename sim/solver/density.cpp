#include "sim/solver/density.h"

#include "sim/boundary/boundary_model.h"
#include "sim/core/parallel.h"

namespace orilla {

template <class Terms>
void computeDensity(const PassContext& ctx, const Terms& terms) {
    const FluidView f = ctx.f;
    const GridView grid = ctx.grid;
    const NeighborListView list = ctx.list;
    const CubicSpline k = ctx.kernel;
    const float m = f.mass;
    ctx.timed("density", [&] {
        parallelFor(ctx.backend, "density", f.n, SPH_LAMBDA(int i) {
            const Vec3 xi = xyz(f.xEval[i]);
            float sum = 0;
            int count = 0;
            // The walk that fills the neighbour list the later passes of the step read.
            grid.forEachNeighbor(xi, k.supportRadius2, [&](int j, Vec3, float r2) {
                const float r = sqrtf(r2);
                sum += k.W(r);
                list.record(i, count++, j, r, k);
            });
            list.finish(i, count);
            f.rho[i] = m * sum;           // the fluid's share; the model's term follows in its own kernel
            f.neighbours[i] = count - 1;  // without i itself
        });
        parallelForSelected(
            ctx.backend, "density.wall", ctx.wallParticles, ctx.lanesFor(terms),
            SPH_LAMBDA(int i, Lanes lanes) {
                // Only the leader reads the fluid's sum it will overwrite (the others' results are
                // not kept), so no lane reads rho_i while the leader writes it.
                const float fluidSum = lanes.leader() ? f.rho[i] : 0.f;
                const float rho = terms.density(i, xyz(f.xEval[i]), fluidSum, f.xEval, lanes);
                if (lanes.leader()) f.rho[i] = rho;
            });
    });
}

#define ORILLA_INSTANTIATE(T) template void computeDensity<T>(const PassContext&, const T&);
ORILLA_FOR_EACH_BOUNDARY_TERMS(ORILLA_INSTANTIATE)
#undef ORILLA_INSTANTIATE

}  // namespace orilla
