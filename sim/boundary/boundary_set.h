// The boundary particles of a scene: one layer of samples on every wall at boundary.spacing (1.9
// R_f by default), placed the model's sample offset behind the geometric surface. Each sample keeps
// its boundary id, and a surface id (one per box face) where the ghost or direct-forcing baseline
// fits its planes to the samples.
// Samples are sorted by cell once, on a grid of their own over the fluid's domain
// (search.boundary_cell_size); kernels walk it from a fluid particle's position.
#pragma once

#include <map>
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

// The scene's model fits wall planes to the samples (boundary.oger2006.planes or
// boundary.becker2009.planes = samples; plane_fit.h), the one reader of their surface ids.
inline bool fitsPlanesToSamples(const SceneDesc& scene) {
    const BoundaryMethodParams& b = scene.boundary;
    return (b.method == BoundaryMethod::Oger2006 && b.oger2006.planes == WallGeometry::Samples) ||
           (b.method == BoundaryMethod::Becker2009 && b.becker2009.planes == WallGeometry::Samples);
}

// The wall velocity at a point of boundary b is surfaces.items[b].velocityAt(p) (one surface per
// boundary, in boundary order; rigid_motion.h).
struct BoundaryView {
    int n = 0;
    const Vec4* x = nullptr;  // w = the sample's volume (Akinci) or 0
    const int* boundaryId = nullptr;
    // BoundarySample::surfaceId and alsoSurfaces; null unless fitsPlanesToSamples(scene).
    const int* surfaceId = nullptr;
    const int* alsoSurfaces = nullptr;
    GridView grid;
    SurfaceList surfaces;
};

// The rigid state of one boundary (snapshots, the dynamic bodies): the pivot's world position
// (a dynamic body's centre of mass), the orientation quaternion relative to the scene's, and the
// velocities.
struct BodyState {
    Vec3 position;
    Vec4 orientation{0.f, 0.f, 0.f, 1.f};
    Vec3 velocity, angularVelocity;
};

// The fluid's force and torque (about the body's centre of mass) on a body over a step.
struct BodyLoad {
    Vec3 force, torque;
};

// The penetration of a body's samples into the other boundaries (contact): the deepest, and the
// depth-weighted sums of the penetrating samples' positions and normals (a flat face resting on a
// floor touches at the centre of its penetrating samples, not at one corner).
struct BodyContact {
    float depth = 0;   // the largest; > 0: penetrating
    float weight = 0;  // sum of the depths
    Vec3 point, normal;  // sum of depth * position, depth * normal
};

// A dynamic body's constants (docs/bodies.md).
struct BodyInertia {
    float mass = 0;
    double inertia[3][3] = {};  // about the centre of mass, in the reference frame
    bool lockTranslation[3] = {false, false, false};
    bool lockRotation[3] = {false, false, false};
    float restitution = 0;
};

// The pose and velocity at time t of a sinusoidal or keyframed motion (docs/bodies.md).
BodyState prescribedState(const MotionDesc& motion, Vec3 pivotRef, double t);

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
    // Rigid motion over the step from `time` to time + dt (docs/bodies.md): a constant motion
    // (and a dynamic body, with the velocities of its last update) is integrated, a sinusoidal or
    // keyframed one placed at its pose and velocity of time + dt; samples and surfaces follow the
    // transform and the samples are sorted by cell again. Static scenes: nothing to do.
    void advance(double time, float dt);
    // Sets boundary `boundary`'s rigid velocity from the next step on (a kinematic boundary driven
    // from outside between steps: the interactive hand). Throws Error for an index out of range.
    void setVelocity(int boundary, Vec3 velocity);

    // Rigid state of every boundary (snapshots) and its restoration (placed there, samples sorted).
    std::vector<BodyState> bodyStates() const { return m_state; }
    void setBodyStates(const std::vector<BodyState>& states);
    // The dynamic bodies (boundary indices) and their constants.
    const std::vector<int>& dynamicBodies() const { return m_dynamic; }
    const BodyInertia& inertia(int boundary) const { return m_inertia.at(boundary); }
    // Semi-implicit update of a dynamic body's velocities over dt from the fluid's load, gravity
    // and the damped settling phase's factor (1: none): v += dt (F / m + g), omega += dt I^-1
    // (tau - omega x I omega) with I = R I_ref R^T; locked axes stay 0. The next advance() moves it.
    void updateBodyVelocity(int boundary, const BodyLoad& load, Vec3 gravity, float dt, float damp);
    // An impulse J at the world point p (contact, the restriction's momentum exchange).
    void applyImpulse(int boundary, Vec3 impulse, Vec3 angularImpulse);
    // Body-tank and body-body contact after advance(), per pair (a dynamic body and another
    // boundary): the body's samples closer than the sample offset to the other's surface are
    // pushed back to it (a pair of dynamic bodies shares the correction by inverse mass), and the
    // approaching relative normal velocity at their depth-weighted centre is reversed with the
    // restitution by equal and opposite impulses (docs/bodies.md, "Contact").
    void resolveContacts();
    bool moving() const { return m_moving; }

private:
    void uploadMotion();    // m_state -> the surfaces' and the samples' transforms
    void placeSamples();    // moveSamples(), then sortSamples()
    void moveSamples();     // x = R (x_ref - pivot_ref) + pivot
    void sortSamples();     // by cell (the models' walks), with their ids
    void ensureReference(); // m_xRef from m_x, the first time the samples move
    RigidMotion motionOf(int boundary) const;
    float inverseMassAlong(int boundary, Vec3 r, Vec3 n) const;

    int m_n = 0;
    float m_offset = 0;
    int m_dimension = 3;
    Buffer<Vec4> m_x;
    Buffer<Vec4> m_xRef;    // the samples in their boundary's reference frame; empty until they move
    Buffer<int> m_boundaryId, m_surfaceId, m_alsoSurfaces;
    Buffer<RigidMotion> m_motion;  // per boundary
    Buffer<Surface> m_surfaces;
    std::vector<Surface> m_hostSurfaces;    // host mesh pointers
    std::vector<Surface> m_deviceSurfaces;  // the same with the backend's mesh pointers
    NeighborGrid m_grid;
    Backend m_backend = Backend::Cpu;
    bool m_moving = false;
    std::vector<MotionDesc> m_motionDesc;  // per boundary
    std::vector<Vec3> m_pivotRef;          // per boundary
    std::vector<BodyState> m_state;        // per boundary
    std::vector<bool> m_isDynamic;         // per boundary
    std::vector<int> m_dynamic;
    std::map<int, BodyInertia> m_inertia;
    Buffer<Vec4> m_scratchX;
    Buffer<int> m_scratchId;
    // Mesh boundaries: the host arrays behind m_hostSurfaces' MeshFields and their copies on the
    // backend behind m_surfaces'.
    struct MeshArrays;
    std::vector<std::shared_ptr<MeshArrays>> m_meshes;
};

}  // namespace orilla
