// Host construction of a mesh's MeshField (mesh_field.h): pseudo-normals, the bounding-volume
// hierarchy and the coarse grid. The arrays live here; MeshField points into them (host) or
// into their device copies (BoundarySet).
#pragma once

#include <vector>

#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_field.h"

namespace orilla::mesh {

struct DistanceOptions {
    bool twoSided = false;
    bool obstacle = true;   // positive outside the mesh (false: a container, positive inside)
    float exactBand = 0.f;  // exact distances where the coarse value is below this (>= c sqrt 3)
    float cellHint = 0.f;   // coarse cell edge at least this (0: bounding box / 64)
};

struct DistanceData {
    std::vector<MeshTriangle> tris;  // in BVH order
    std::vector<BvhNode> nodes;
    std::vector<float> phi;
    MeshField params;  // grid geometry and flags; pointers unset

    // The field with host pointers into this object.
    MeshField field() const {
        MeshField f = params;
        f.phi = phi.data();
        f.nodes = nodes.data();
        f.tris = tris.data();
        return f;
    }
};

DistanceData buildDistance(const TriMesh& mesh, const DistanceOptions& options);

}  // namespace orilla::mesh
