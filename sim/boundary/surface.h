// The geometric surfaces of a scene's boundaries and their signed distance phi (positive on the
// fluid side). Every boundary method is measured against phi — penetration is phi < 0 — never
// against a method's own stand-off (docs/method.md, "What to measure").
#pragma once

#include "sim/boundary/rigid_motion.h"
#include "sim/core/vec.h"
#include "sim/mesh/mesh_field.h"

namespace orilla {

enum FaceBit : unsigned {
    kFaceMinusX = 1, kFacePlusX = 2, kFaceMinusY = 4, kFacePlusY = 8, kFaceMinusZ = 16, kFacePlusZ = 32
};

// n / |n|, or zero where n vanishes (the unit normal of a signed distance's gradient).
SPH_HOST_DEVICE inline Vec3 unitOrZero(Vec3 n) {
    const float len = length(n);
    return len > 0.f ? n / len : Vec3{};
}

// A predicted position xp held at `contact` from the plane (grad phi, phi) of the nearest surface,
// evaluated at xe and linearised about it (the PCISPH prediction of a model whose wall will hold
// the particle there: Perea-Cordero's solver_contact, Becker's).
SPH_HOST_DEVICE inline Vec3 holdAtContact(Vec4 plane, Vec3 xe, Vec3 xp, float contact) {
    const Vec3 n = xyz(plane);
    const float phi = plane.w + dot(n, xp - xe);
    return phi < contact ? xp + n * (contact - phi) : xp;
}

struct Surface {
    Vec3 min, max;           // in the reference frame (rigid_motion.h)
    int inside = 1;          // 1: container (fluid within), 0: obstacle (fluid outside)
    unsigned faces = 63;     // container walls present (open faces are not walls)
    int dimension = 3;
    int kind = 0;            // 0: a box (min, max above); 1: a mesh (min, max: its bounds)
    MeshField mesh;          // kind 1: the mesh's signed distance (sim/mesh/mesh_field.h)
    // The boundary's rigid transform and velocity: queries take the point into the reference
    // frame, where the box bounds and the mesh's distance field were built.
    RigidMotion motion;

    // The wall's velocity at p: v + omega x (p - pivot).
    SPH_HOST_DEVICE Vec3 velocityAt(Vec3 p) const { return motion.velocityAt(p); }

    // A container box (kind 0, inside): visit(phi, n) for each present wall face, phi the
    // distance of p from its plane and n its unit normal into the fluid (y faces only in 3-D).
    // A moving box: the distances in its reference frame, the normals turned into the world.
    template <class Visit>
    SPH_HOST_DEVICE void forEachWallFace(Vec3 pWorld, Visit&& visit) const {
        const Vec3 p = motion.toReference(pWorld);
        const RigidMotion& m = motion;
        if (faces & kFaceMinusX) visit(p.x - min.x, m.directionToWorld(Vec3{1.f, 0.f, 0.f}));
        if (faces & kFacePlusX) visit(max.x - p.x, m.directionToWorld(Vec3{-1.f, 0.f, 0.f}));
        if (dimension == 3) {
            if (faces & kFaceMinusY) visit(p.y - min.y, m.directionToWorld(Vec3{0.f, 1.f, 0.f}));
            if (faces & kFacePlusY) visit(max.y - p.y, m.directionToWorld(Vec3{0.f, -1.f, 0.f}));
        }
        if (faces & kFaceMinusZ) visit(p.z - min.z, m.directionToWorld(Vec3{0.f, 0.f, 1.f}));
        if (faces & kFacePlusZ) visit(max.z - p.z, m.directionToWorld(Vec3{0.f, 0.f, -1.f}));
    }

    // Signed distance to the walls, positive on the fluid side (a rigid transform keeps
    // distances: evaluated at the reference-frame point). kBoxes: the caller knows every surface
    // is a box, and the mesh's distance is left out of the code (the same value for a box; on
    // the GPU the mesh's inlined distance would set a kernel's registers).
    template <bool kBoxes = false>
    SPH_HOST_DEVICE float signedDistance(Vec3 pWorld) const {
        const Vec3 p = motion.toReference(pWorld);
        if (!kBoxes && kind == 1) return mesh.signedDistance(p);
        if (inside) {
            float d = kHuge;
            if (faces & kFaceMinusX) d = minOf(d, p.x - min.x);
            if (faces & kFacePlusX) d = minOf(d, max.x - p.x);
            if (dimension == 3) {
                if (faces & kFaceMinusY) d = minOf(d, p.y - min.y);
                if (faces & kFacePlusY) d = minOf(d, max.y - p.y);
            }
            if (faces & kFaceMinusZ) d = minOf(d, p.z - min.z);
            if (faces & kFacePlusZ) d = minOf(d, max.z - p.z);
            return d;
        }
        // Obstacle: the exact box distance, negative inside the solid.
        const Vec3 c = (min + max) * 0.5f, half = (max - min) * 0.5f;
        float qx = fabsf(p.x - c.x) - half.x, qz = fabsf(p.z - c.z) - half.z;
        float qy = dimension == 3 ? fabsf(p.y - c.y) - half.y : -kHuge;
        const float ox = maxOf(qx, 0.f), oy = maxOf(qy, 0.f), oz = maxOf(qz, 0.f);
        return sqrtf(ox * ox + oy * oy + oz * oz) + minOf(maxOf(qx, maxOf(qy, qz)), 0.f);
    }
    // grad phi by central differences of step e (y skipped in 2-D), not normalised.
    SPH_HOST_DEVICE Vec3 gradient(Vec3 p, float e, bool flat) const {
        const Vec3 ex{e, 0.f, 0.f}, ey{0.f, e, 0.f}, ez{0.f, 0.f, e};
        return Vec3{signedDistance(p + ex) - signedDistance(p - ex),
                    flat ? 0.f : signedDistance(p + ey) - signedDistance(p - ey),
                    signedDistance(p + ez) - signedDistance(p - ez)} / (2.f * e);
    }
    // The unit normal into the fluid (grad phi normalised; zero where it vanishes).
    SPH_HOST_DEVICE Vec3 unitNormal(Vec3 p, float e, bool flat) const {
        return unitOrZero(gradient(p, e, flat));
    }
};

// The world bounding box of a surface's box (min, max) under its transform: the box of its eight
// turned corners (the box itself for a translation only, as the hand moves).
inline void worldBounds(const Surface& s, Vec3& lo, Vec3& hi) {
    lo = Vec3{kHuge, kHuge, kHuge};
    hi = Vec3{-kHuge, -kHuge, -kHuge};
    for (int c = 0; c < 8; ++c) {
        const Vec3 corner{c & 1 ? s.max.x : s.min.x, c & 2 ? s.max.y : s.min.y, c & 4 ? s.max.z : s.min.z};
        const Vec3 w = s.motion.toWorld(corner);
        lo = vmin(lo, w);
        hi = vmax(hi, w);
    }
}

struct SurfaceList {
    const Surface* items = nullptr;
    int count = 0;

    // kBoxes: every surface is a box (Surface::signedDistance); the same values.
    template <bool kBoxes = false>
    SPH_HOST_DEVICE float signedDistance(Vec3 p) const {
        float d = kHuge;
        for (int s = 0; s < count; ++s) d = minOf(d, items[s].template signedDistance<kBoxes>(p));
        return d;
    }
    // The surface nearest to p (-1 when there is none), its signed distance into *phi.
    template <bool kBoxes = false>
    SPH_HOST_DEVICE int nearest(Vec3 p, float* phi) const {
        int best = -1;
        *phi = kHuge;
        for (int s = 0; s < count; ++s) {
            const float d = items[s].template signedDistance<kBoxes>(p);
            if (d < *phi) *phi = d, best = s;
        }
        return best;
    }
    // A surface lies within `far` of p.
    template <bool kBoxes = false>
    SPH_HOST_DEVICE bool within(Vec3 p, float far) const {
        float phi;
        nearest<kBoxes>(p, &phi);
        return phi < far;
    }
    // grad phi by central differences of step e (y skipped in 2-D), not normalised.
    template <bool kBoxes = false>
    SPH_HOST_DEVICE Vec3 gradient(Vec3 p, float e, bool flat) const {
        const Vec3 ex{e, 0.f, 0.f}, ey{0.f, e, 0.f}, ez{0.f, 0.f, e};
        return Vec3{signedDistance<kBoxes>(p + ex) - signedDistance<kBoxes>(p - ex),
                    flat ? 0.f : signedDistance<kBoxes>(p + ey) - signedDistance<kBoxes>(p - ey),
                    signedDistance<kBoxes>(p + ez) - signedDistance<kBoxes>(p - ez)} / (2.f * e);
    }
    // The nearest surface's plane at p: (unit normal into the fluid, phi), and that surface's
    // index into *which when given; (0, 0, 0, kHuge) and -1 where no surface lies within `far`.
    template <bool kBoxes = false>
    SPH_HOST_DEVICE Vec4 nearestPlane(Vec3 p, float e, bool flat, float far, int* which = nullptr) const {
        float phi;
        const int s = nearest<kBoxes>(p, &phi);
        if (which) *which = phi < far ? s : -1;
        if (!(phi < far)) return Vec4{0.f, 0.f, 0.f, kHuge};
        const Vec3 n = unitOrZero(gradient<kBoxes>(p, e, flat));
        return Vec4{n.x, n.y, n.z, phi};
    }
    // nearestPlane, and in *obstacle the nearest mesh or obstacle box within `far` (the ghost
    // fluid's tangent plane; a container's faces it takes analytically): its index s when it is
    // also the nearest surface (the returned plane is its own), -(s + 2) when a container face is
    // nearer (its plane is then evaluated where needed), -1 when none lies within `far`.
    SPH_HOST_DEVICE Vec4 nearestPlaneAndObstacle(Vec3 p, float e, bool flat, float far, int* obstacle) const {
        int best = -1, bestObstacle = -1;
        float phi = kHuge, phiObstacle = kHuge;
        for (int s = 0; s < count; ++s) {
            const float d = items[s].signedDistance(p);
            if (d < phi) phi = d, best = s;
            const bool container = items[s].kind == 0 && items[s].inside;
            if (!container && d < phiObstacle) phiObstacle = d, bestObstacle = s;
        }
        *obstacle = !(phiObstacle < far) ? -1 : (bestObstacle == best ? best : -(bestObstacle + 2));
        if (!(phi < far)) return Vec4{0.f, 0.f, 0.f, kHuge};
        const Vec3 n = unitOrZero(gradient(p, e, flat));
        return Vec4{n.x, n.y, n.z, phi};
    }
};

// The nearest surface's plane (SurfaceList::nearestPlane) at each particle's evaluation point.
// Either stored per particle by a model's prepare pass, or, in container boxes, whose distance is
// a few flops, evaluated where it is read: the prepare pass then stores one byte per particle,
// whether a surface lies within `far` (16 + 4 B of plane and obstacle become 1), and the plane of
// a particle that has one is the same function of the same point as the stored one (the surfaces
// do not move between the prepare pass and the restriction, and there is no FMA contraction on
// either backend: ORILLA_CUDA_FMAD=OFF, the default), so the floats are the same.
struct NearestPlanes {
    const Vec4* stored = nullptr;          // per particle at xEval; null: evaluated (boxes only)
    const unsigned char* near = nullptr;   // evaluated: 1 where a surface lies within `far`
    SurfaceList surfaces;
    float e = 0, far = 0;                  // the central differences' step; beyond `far`: no plane
    bool flat = false;

    // The models' planes: no plane beyond the support, central differences of 1e-3 of it (their
    // prepare passes' step). stored null: evaluated, with `near` from the prepare pass.
    static NearestPlanes make(const Vec4* stored, const unsigned char* near, const SurfaceList& surfaces,
                              float supportRadius, bool flat) {
        return NearestPlanes{stored, near, surfaces, 1e-3f * supportRadius, supportRadius, flat};
    }

    SPH_HOST_DEVICE bool nearSurface(int i) const { return stored ? stored[i].w < far : near && near[i]; }
    SPH_HOST_DEVICE Vec4 at(int i, Vec3 xEval) const {
        if (stored) return stored[i];
        return nearSurface(i) ? surfaces.nearestPlane<true>(xEval, e, flat, far) : Vec4{0.f, 0.f, 0.f, kHuge};
    }
    // at(i, xEval).w without the normal: phi, or kHuge beyond `far`.
    SPH_HOST_DEVICE float distance(int i, Vec3 xEval) const {
        if (stored) return stored[i].w;
        if (!nearSurface(i)) return kHuge;
        float phi;
        surfaces.nearest<true>(xEval, &phi);
        return phi;
    }
};

}  // namespace orilla
