#include "sim/mesh/mesh_boundary.h"

#include <cmath>
#include <cstdio>

#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/mesh/mesh_cache.h"

namespace orilla::mesh {

bool isTwoSided(const BoundaryDesc& d, const MeshReport& r) {
    switch (d.sides) {
        case MeshSides::Two: return true;
        case MeshSides::One: return false;
        case MeshSides::Auto: break;
    }
    return r.boundaryEdges > 0;
}

MeshBoundary buildMeshBoundary(const BoundaryDesc& d, float spacing, float offset,
                               float exactBand) {
    MeshBoundary b;
    b.mesh = loadMesh(d.mesh, d.transform);
    // A mesh a few samples across is almost certainly in the wrong units (mm for m).
    const float diag = length(b.mesh->report.max - b.mesh->report.min);
    if (diag < 3.f * spacing)
        std::fprintf(stderr, "%s: warning: the mesh is %.3g sample spacings across (wrong units? "
                             "use transform.scale)\n", d.mesh.c_str(), diag / spacing);
    b.twoSided = isTwoSided(d, b.mesh->report);
    // method.md, "Thin sheets": an open sheet is sampled two-sided with offset 0.
    b.offset = b.twoSided ? 0.f : offset;
    DistanceOptions dopt;
    dopt.twoSided = b.twoSided;
    dopt.obstacle = d.orientation == Orientation::Outside;
    dopt.exactBand = exactBand;
    dopt.cellHint = spacing;
    b.distance = buildDistance(b.mesh->mesh, dopt);
    SampleOptions so;
    so.spacing = spacing;
    so.offset = b.offset;
    so.obstacle = dopt.obstacle;
    const MeshField field = b.distance.field();
    b.samples = cachedSamples(sampleKey(*b.mesh, so, b.twoSided),
                              [&] { return sampleSurface(b.mesh->mesh, so, &field); });
    if (b.samples.position.empty())
        throw Error(d.mesh + ": the mesh gave no boundary samples");
    return b;
}

std::vector<Vec3> fillMesh(const FluidBlock& blk, float s, int dimension) {
    if (dimension != 3) throw Error(blk.mesh + ": mesh fluid blocks need a 3-D scene");
    std::shared_ptr<const LoadedMesh> m = loadMesh(blk.mesh, blk.transform);
    if (!m->report.watertight)
        throw Error(blk.mesh + ": a fluid block mesh must be closed (watertight); it has " +
                    std::to_string(m->report.boundaryEdges) + " open and " +
                    std::to_string(m->report.nonManifoldEdges) + " non-manifold edges");
    DistanceOptions o;
    o.obstacle = false;  // positive inside
    o.cellHint = s;
    const DistanceData dd = buildDistance(m->mesh, o);
    const MeshField f = dd.field();
    const Vec3 lo = m->report.min, hi = m->report.max;
    const int nx = static_cast<int>(std::ceil((hi.x - lo.x) / s)),
              ny = static_cast<int>(std::ceil((hi.y - lo.y) / s)),
              nz = static_cast<int>(std::ceil((hi.z - lo.z) / s));
    const size_t n = size_t(nx) * ny * nz;
    if (n > size_t(2e8)) throw Error(blk.mesh + ": the fluid block would hold too many particles");
    std::vector<char> inside(n, 0);
    char* in = inside.data();
    parallelFor(Backend::Cpu, "mesh_fill", static_cast<int>(n), [=](int i) {
        const int ix = i % nx, iy = (i / nx) % ny, iz = i / (nx * ny);
        const Vec3 p{lo.x + (ix + 0.5f) * s, lo.y + (iy + 0.5f) * s, lo.z + (iz + 0.5f) * s};
        in[i] = f.signedDistance(p) > 0.f;
    });
    std::vector<Vec3> out;
    for (size_t i = 0; i < n; ++i)
        if (inside[i]) {
            const int ix = int(i % nx), iy = int((i / nx) % ny), iz = int(i / (size_t(nx) * ny));
            out.push_back(Vec3{lo.x + (ix + 0.5f) * s, lo.y + (iy + 0.5f) * s, lo.z + (iz + 0.5f) * s});
        }
    return out;
}

}  // namespace orilla::mesh
