// The fluid's surface as a closed triangle mesh for other tools (Blender): `--export surface.ply,
// surface.obj` (app/exports.h), one mesh per frame. Host API; the passes are one kernel source
// (parallelFor with SPH_LAMBDA over the neighbour grid), so the mesh is made on the simulation's
// backend and nvcc compiles the same passes for CUDA.
//
// Field: the normalised kernel colour field c(x) = sum_j V W(|x - x_j|) with V = spacing^3 (a
// particle's rest volume) and the cubic spline W [Monaghan 2005] of support `support` spacings:
// c = 1 inside the fluid at rest density, 0 beyond a support of the fluid; for a flat free surface
// the iso level 0.5 lies half a spacing beyond the outermost particle centres, where the fluid's
// volume (one spacing^3 per particle) ends, so the mesh encloses about the fluid's volume (the
// colour field of [Müller, Charypar & Gross 2003], normalised by the rest volume).
// Surface: marching tetrahedra (the marching-cubes cell split into the six Kuhn tetrahedra of its
// main diagonal [Doi & Koide 1991]) over a grid of `cell` spacings: no ambiguous cases, and a
// face shared by two cells is split along the same diagonal in both, so the mesh is closed
// (every edge shared by two triangles) wherever the field is, which the grid's outer layer
// (forced outside) guarantees. Vertices on grid edges, linearly interpolated; triangles wound
// counter-clockwise seen from outside (c < iso); vertex normals -grad c / |grad c| of the field
// itself at the vertex. Deterministic: every pass writes its own slots (counts per node or cell,
// an exclusive scan, then the writes), so the mesh is bit-identical at any CPU thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/core/backend.h"
#include "sim/core/vec.h"

namespace orilla {

class Simulation;

struct SurfaceParams {
    float spacing = 0.02f;  // the fluid's particle spacing [m]
    float cell = 0.5f;      // marching grid cell [spacings]
    float support = 2.5f;   // support radius of the colour field's kernel [spacings]
    float iso = 0.5f;       // the surface's level of c
    // Nodes are kept within this box grown by a support (lost particles far away do not stretch
    // the grid); an empty box (min > max): the particles' bounding box only.
    Vec3 clampMin{1, 1, 1}, clampMax{0, 0, 0};
};

struct SurfaceMesh {
    double time = 0;  // [s] of the state
    long step = 0;
    std::vector<Vec3> vertices, normals;  // [m], unit outward normals
    std::vector<uint32_t> triangles;      // three vertex indices each, counter-clockwise from outside
    size_t triangleCount() const { return triangles.size() / 3; }
    // Grid of the extraction (for messages and run.json).
    int nodes[3] = {0, 0, 0};
};

// The surface of n particles at `positions` (an array on `backend`, Vec4 with w unused). 3-D only.
SurfaceMesh extractSurface(Backend backend, const Vec4* positions, int n, const SurfaceParams& params);
// The surface of the simulation's fluid now (positions at time()), with the scene's
// output.surface_* and the domain as the clamp box.
SurfaceMesh fluidSurface(Simulation& sim);
SurfaceParams surfaceParamsOf(const Simulation& sim);

// Binary little-endian PLY: `vertex` (float x y z nx ny nz) and `face` (list uchar uint
// vertex_indices), a comment with time, step and the field's parameters.
void writeSurfacePly(const std::string& path, const SurfaceMesh& mesh, const SurfaceParams& params);
// Wavefront OBJ: v, vn and f a//a b//b c//c (1-based), floats with 9 significant digits (exact).
void writeSurfaceObj(const std::string& path, const SurfaceMesh& mesh, const SurfaceParams& params);

}  // namespace orilla
