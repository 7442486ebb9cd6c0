// A mesh boundary put together: the loaded mesh, its signed distance and its samples
// (BoundarySet::build), and the fill of a mesh fluid block (initialFluid).
#pragma once

#include <memory>
#include <vector>

#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_distance.h"
#include "sim/mesh/mesh_sampler.h"
#include "sim/scene.h"

namespace orilla::mesh {

struct MeshBoundary {
    std::shared_ptr<const LoadedMesh> mesh;
    DistanceData distance;
    SurfaceSamples samples;
    bool twoSided = false;
    float offset = 0;  // the offset used (0 for a two-sided sheet)
};

bool isTwoSided(const BoundaryDesc& d, const MeshReport& r);
// `offset`: the model's sample offset; `exactBand`: exact distances within it (>= a support).
MeshBoundary buildMeshBoundary(const BoundaryDesc& d, float spacing, float offset,
                               float exactBand);

// Lattice points (spacing s, centres at (i + 1/2) s from the bounding box's low corner, as a box
// block's) inside the closed mesh of block `b`: N s^3 estimates the enclosed volume.
std::vector<Vec3> fillMesh(const FluidBlock& b, float spacing, int dimension);

}  // namespace orilla::mesh
