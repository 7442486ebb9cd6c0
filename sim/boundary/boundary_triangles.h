// A plain triangle view of each boundary for drawing (docs/rendering.md, "Boundaries"): positions,
// normals, per-vertex colours and indices in the boundary's reference frame (the scene's
// coordinates at t = 0, rigid_motion.h), so that a renderer uploads them once and places them per
// frame with the boundary's rigid transform. Boxes are triangulated from the faces that are walls,
// meshes from the imported file (sim/mesh). No GL; host only.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/core/vec.h"
#include "sim/scene.h"

namespace orilla {

struct BoundaryTriangles {
    // Wound counter-clockwise seen from the side away from the box's or the mesh's interior
    // (a box's outside, a closed mesh's outside): for a container the fluid sees the back faces,
    // for an obstacle the front faces.
    std::vector<Vec3> positions;
    std::vector<Vec3> normals;      // unit, per vertex, on the front side
    std::vector<Vec4> colors;       // per vertex: a mesh material's diffuse colour, w = 1; w = 0: none
    std::vector<uint32_t> indices;  // three per triangle
    bool fluidInside = true;        // a container: the fluid lies on the back side of the triangles
    bool twoSided = false;          // fluid on both sides (an open sheet; 2-D walls, which lie in the plane)
};

// Boundary `b` of `scene`. A box in 3-D: one quad per wall face (a container's `faces`, every face
// of an obstacle). In 2-D (the x-z plane, seen along y) a wall is a band in the plane y = 0 on the
// solid side of each wall face, `fluid.spacing` wide, and an obstacle its x-z rectangle. A mesh:
// its triangles as the simulation reads them (imported, transformed, consistently oriented), with
// the file's vertex normals where it has them (smooth) or each triangle's own (flat), and its
// materials' diffuse colours. Throws Error (naming the file) where the mesh cannot be read.
BoundaryTriangles boundaryTriangles(const SceneDesc& scene, int b);

}  // namespace orilla
