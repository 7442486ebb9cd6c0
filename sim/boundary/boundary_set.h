// The boundary particles of a scene: one layer of samples on every wall at boundary.spacing (1.9
// R_f by default), placed the model's sample offset behind the geometric surface. Each sample keeps
// its boundary id and a surface id (one per box face) for the ghost and direct-forcing baselines.
// Samples are sorted by cell once, on the same grid geometry as the fluid, so kernels walk them with
// the fluid particle's own cell coordinates.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sim/boundary/surface.h"
#include "sim/grid.h"
#include "sim/scene.h"

namespace orilla {

struct BoundarySample {
    Vec3 position;
    int boundaryId = 0;
    int surfaceId = 0;
    // A box's edge or corner sample lies on two or three faces: the others' ids, packed
    // (second + 1) | (third + 1) << 16 (0: none), so that each face's plane fit has its edge.
    int alsoSurfaces = 0;
};

// The surface ids of a sample: visit(id) for its own and those packed in alsoSurfaces.
template <class Visit>
SPH_HOST_DEVICE void forEachSurfaceOf(int surfaceId, int alsoSurfaces, Visit&& visit) {
    visit(surfaceId);
    if (alsoSurfaces & 0xffff) visit((alsoSurfaces & 0xffff) - 1);
    if (alsoSurfaces >> 16) visit((alsoSurfaces >> 16) - 1);
}

// Samples the walls of `desc` (a box; meshes: sim/mesh/mesh_boundary.h) on a lattice of at most `spacing`, `offset` behind the surface
// (outwards for a container, inwards for an obstacle). Edges and corners are sampled explicitly;
// samples shared by two faces are kept once, by the first face (the others' ids in alsoSurfaces).
// Deterministic.
std::vector<BoundarySample> sampleBox(const BoundaryDesc& desc, int boundaryId, int firstSurfaceId,
                                      float spacing, float offset, int dimension);
unsigned faceMask(const std::vector<std::string>& faces);

struct BoundaryView {
    int n = 0;
    const Vec4* x = nullptr;  // w = the sample's volume (Akinci) or 0
    const int* boundaryId = nullptr;
    const int* surfaceId = nullptr;
    const int* alsoSurfaces = nullptr;  // BoundarySample::alsoSurfaces
    const Vec3* boundaryVelocity = nullptr;  // per boundary id
    GridView grid;
    SurfaceList surfaces;
};

class BoundarySet {
public:
    void build(const SceneDesc& scene, Backend backend, const GridGeometry& geometry,
               float spacing, float offset);
    int size() const { return m_n; }
    BoundaryView view() const;
    Buffer<Vec4>& positions() { return m_x; }  // models may store per-sample data in w
    std::vector<Surface> hostSurfaces() const { return m_hostSurfaces; }
    SurfaceList surfaces() const {
        return SurfaceList{m_surfaces.data(), static_cast<int>(m_surfaces.size())};
    }
    float offset() const { return m_offset; }
    // Rigid motion over one step: every boundary with a velocity moves its samples and surface by
    // velocity * dt, and the samples are sorted by cell again. Static scenes: nothing to do.
    void advance(float dt);
    // Sets boundary `boundary`'s rigid velocity from the next step on (a kinematic boundary driven
    // from outside between steps: the interactive hand). Throws Error for an index out of range.
    void setVelocity(int boundary, Vec3 velocity);

private:
    int m_n = 0;
    float m_offset = 0;
    Buffer<Vec4> m_x;
    Buffer<int> m_boundaryId, m_surfaceId, m_alsoSurfaces;
    Buffer<Vec3> m_velocity;
    Buffer<Surface> m_surfaces;
    std::vector<Surface> m_hostSurfaces;
    NeighborGrid m_grid;
    Backend m_backend = Backend::Cpu;
    bool m_moving = false;
    Buffer<Vec4> m_scratchX;
    Buffer<int> m_scratchId;
    // Mesh boundaries: the host arrays behind m_hostSurfaces' MeshFields and their copies on the
    // backend behind m_surfaces'.
    struct MeshArrays;
    std::vector<std::shared_ptr<MeshArrays>> m_meshes;
};

}  // namespace orilla
