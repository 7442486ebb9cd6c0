// Triangle meshes for boundaries and fluid blocks: import through assimp (any format it reads),
// the scene's transform, and the checks that turn a bad file into a message naming it instead of
// a crash or a silent empty boundary (docs/meshes.md). Host only.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/core/vec.h"
#include "sim/scene.h"

namespace orilla::mesh {

// The scene's MeshTransform: scale, then rotation (degrees about x, then y, then z:
// R = Rz Ry Rx), then translation.
struct Transform : MeshTransform {
    Transform() = default;
    Transform(const MeshTransform& t) : MeshTransform(t) {}
    Vec3 apply(Vec3 p) const;
    // A surface normal under the transform: the inverse transpose of the scale and rotation (no
    // translation), normalised.
    Vec3 applyToNormal(Vec3 n) const;
    bool isIdentity() const;
};

struct TriMesh {
    std::vector<Vec3> vertices;
    std::vector<std::array<int, 3>> triangles;
    // For drawing only (importMesh with attributes; empty otherwise), per triangle: its corners'
    // normals from the file (zero where it has none) and its material's diffuse colour (w = 1;
    // w = 0: none). transformMesh and analyzeMesh keep them with their triangles.
    std::vector<std::array<Vec3, 3>> cornerNormals;
    std::vector<Vec4> colors;
};

// What analyze() found. Errors throw; these are the warnings and the numbers mesh-info prints.
struct MeshReport {
    std::string file;
    size_t inputTriangles = 0;     // as imported
    size_t degenerate = 0;         // zero-area triangles, removed
    size_t boundaryEdges = 0;      // edges with one triangle: the mesh is open
    size_t nonManifoldEdges = 0;   // edges with three or more triangles
    size_t flippedTriangles = 0;   // re-oriented to agree with their neighbours
    bool invertedNormals = false;  // the closed mesh had inward normals: flipped
    bool watertight = false;       // every edge has exactly two consistently oriented triangles
    double area = 0, volume = 0;   // volume: of the closed mesh (divergence theorem)
    Vec3 min, max;                 // bounding box
    std::vector<std::string> warnings;
};

// Reads any format assimp knows; every mesh of the file, with its node transforms. Throws Error
// naming `path` when the file is missing, unreadable or holds no triangles.
// `attributes`: also the file's vertex normals and material colours (TriMesh::cornerNormals,
// colors), for drawing; the simulation does without them.
TriMesh importMesh(const std::string& path, bool attributes = false);
// Applies `t` to every vertex (a mirroring scale flips the triangles back to their orientation).
void transformMesh(TriMesh& m, const Transform& t);
// Removes degenerate triangles, re-orients the triangles consistently (a breadth-first walk
// over manifold edges) and outwards (positive volume) where the mesh is closed, and reports the
// rest. Throws Error when nothing is left.
MeshReport analyzeMesh(TriMesh& m, const std::string& file);

// A mesh ready for sampling and signed distances: imported, transformed and analysed once per
// process (boundaries and fluid blocks that name the same file share it).
struct LoadedMesh {
    TriMesh mesh;
    MeshReport report;
    uint64_t contentHash = 0;  // of the file's bytes (the sample cache key)
    Transform transform;
};
std::shared_ptr<const LoadedMesh> loadMesh(const std::string& path, const Transform& t);

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = 1469598103934665603ull);

}  // namespace orilla::mesh
