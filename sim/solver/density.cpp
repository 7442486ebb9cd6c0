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
        if (ctx.listTwoPhase && list.index) {
            // Two phases (search.list_two_phase; docs/method.md, "Neighbour lists"): the walk
            // records the indices only, then the sum and the gradient factors run over the stored
            // row, with rij and r recomputed from the same positions by the same expression: the
            // same floats in the same order. On a GPU the lanes of a warp accept their candidates
            // at different iterations of the walk (a third of them at once in a spread flow), and
            // there the kernel's evaluation ran at that fraction of the lanes; over the rows they
            // step together. A kernel of its own, so that the one-phase kernel keeps its registers.
            // The row loop is FluidNeighbors::forEachWithGradient's without the factors it would
            // read: calling it (with the factors nulled at run time) compiled both of its loops,
            // 42 registers against this kernel's 36 (ptxas, sm_90).
            parallelFor(ctx.backend, "density", f.n, SPH_LAMBDA(int i) {
                const Vec3 xi = xyz(f.xEval[i]);
                int count = 0;
                grid.forEachNeighbor(xi, k.supportRadius2, [&](int j, Vec3, float) { list.recordIndex(i, count++, j); });
                list.finish(i, count);
                float sum = 0;
                if (count <= list.capacity) {
                    const int* row = list.index + i * list.rowStride;
                    for (int s = 0; s < count; ++s) {
                        const Vec4 q = grid.positions[row[s * list.slotStride]];
                        const Vec3 rij{xi.x - q.x, xi.y - q.y, xi.z - q.z};  // as forEachNeighbor computes it
                        const float r = sqrtf(dot(rij, rij));
                        sum += k.W(r);
                        list.recordGradient(i, s, r, k);
                    }
                } else {
                    // More neighbours than slots: the walk again, summing.
                    grid.forEachNeighbor(xi, k.supportRadius2, [&](int, Vec3, float r2) { sum += k.W(sqrtf(r2)); });
                }
                f.rho[i] = m * sum;
                f.neighbours[i] = count - 1;
            });
        } else {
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
        }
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
