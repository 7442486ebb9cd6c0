// The signed distance of a mesh surface, evaluable in kernels (computeStats counts phi < 0 on
// the GPU) and on the host (the fill, the sampler's thin-part check).
//
// Two levels (docs/meshes.md, "Signed distance"):
//  - a coarse grid of clamped signed distances phi_B = clamp(phi, -B, B) at the nodes, read with
//    trilinear interpolation. phi is 1-Lipschitz, so the interpolant g is within c*sqrt(3) of
//    phi_B (c = the cell edge: g is a convex combination of node values, each node within
//    c*sqrt(3) of the point). Where |g| >= exactBand (>= c*sqrt(3)) the sign of g is the sign
//    of phi and g is returned;
//  - closer than that, the exact distance to the triangles, found in a bounding-volume
//    hierarchy with the search radius |g| + c*sqrt(3), signed by the angle-weighted
//    pseudo-normal of the nearest feature (face, edge or vertex) [Baerentzen & Aanaes 2005,
//    "Signed distance computation using the angle weighted pseudonormal", IEEE TVCG 11(3)].
// So penetration (phi < 0) and the near-wall distances are measured against the triangles
// exactly (to float rounding), and the coarse grid only answers "far from the surface".
#pragma once

#include "sim/core/vec.h"

namespace orilla {

struct MeshTriangle {
    Vec3 a, b, c;
    Vec3 n;           // unit face normal (outwards for a closed, consistently oriented mesh)
    Vec3 ne[3];       // edge pseudo-normals of ab, bc, ca
    Vec3 nv[3];       // vertex pseudo-normals of a, b, c
    unsigned open = 0;  // bits 0-2: edge ab/bc/ca is open; bits 3-5: vertex a/b/c lies on an open edge
};

struct BvhNode {
    Vec3 lo;
    int first = 0;  // leaf: first triangle; inner: the second child (the first is this + 1)
    Vec3 hi;
    int count = 0;  // leaf: triangle count; inner: 0
};

// Closest point on triangle abc to p [Ericson, Real-Time Collision Detection, 2005, §5.1.5].
// `feature`: 0 the face, 1-3 the edge ab/bc/ca, 4-6 the vertex a/b/c.
SPH_INLINE Vec3 closestOnTriangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c, int& feature) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const float d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0.f && d2 <= 0.f) { feature = 4; return a; }
    const Vec3 bp = p - b;
    const float d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0.f && d4 <= d3) { feature = 5; return b; }
    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0.f && d1 >= 0.f && d3 <= 0.f) {
        feature = 1;
        return a + ab * (d1 / (d1 - d3));
    }
    const Vec3 cp = p - c;
    const float d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0.f && d5 <= d6) { feature = 6; return c; }
    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0.f && d2 >= 0.f && d6 <= 0.f) {
        feature = 3;
        return a + ac * (d2 / (d2 - d6));
    }
    const float va = d3 * d6 - d5 * d4;
    if (va <= 0.f && (d4 - d3) >= 0.f && (d5 - d6) >= 0.f) {
        feature = 2;
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    const float denom = 1.f / (va + vb + vc);
    feature = 0;
    return a + ab * (vb * denom) + ac * (vc * denom);
}

SPH_INLINE float boxDistance2(Vec3 p, Vec3 lo, Vec3 hi) {
    const float dx = maxOf(maxOf(lo.x - p.x, 0.f), p.x - hi.x);
    const float dy = maxOf(maxOf(lo.y - p.y, 0.f), p.y - hi.y);
    const float dz = maxOf(maxOf(lo.z - p.z, 0.f), p.z - hi.z);
    return dx * dx + dy * dy + dz * dz;
}

struct MeshField {
    const float* phi = nullptr;  // nx * ny * nz node values, x fastest
    Vec3 origin;
    float cell = 1.f;
    int nx = 0, ny = 0, nz = 0;
    float exactBand = 0.f;       // exact query where |g| < exactBand
    const BvhNode* nodes = nullptr;
    const MeshTriangle* tris = nullptr;
    int twoSided = 0;            // 1: unsigned distance (an open sheet: its mid-surface)
    float orient = 1.f;          // +1: positive outside the mesh (obstacle); -1: inside (container)

    // Exact distance within `radius` (unsigned in `dist`); returns false if no triangle is
    // that close. `side`: the pseudo-normal sign times orient (+1 on the fluid side); a nearest
    // feature on an open edge counts as the fluid side (penetration = crossing the surface).
    SPH_HOST_DEVICE bool exact(Vec3 p, float radius, float& dist, float& side) const {
        float best2 = radius * radius;
        bool found = false;
        int stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const int i = stack[--top];
            const BvhNode nd = nodes[i];
            if (boxDistance2(p, nd.lo, nd.hi) > best2) continue;
            if (nd.count > 0) {
                for (int t = nd.first; t < nd.first + nd.count; ++t) {
                    const MeshTriangle& tr = tris[t];
                    int f = 0;
                    const Vec3 q = closestOnTriangle(p, tr.a, tr.b, tr.c, f);
                    const Vec3 d = p - q;
                    const float d2 = dot(d, d);
                    if (d2 < best2 || (!found && d2 <= best2)) {
                        best2 = d2;
                        found = true;
                        const Vec3 n = f == 0 ? tr.n : (f <= 3 ? tr.ne[f - 1] : tr.nv[f - 4]);
                        const bool open = f > 0 && ((tr.open >> (f - 1)) & 1u) != 0;
                        side = open ? 1.f : (dot(d, n) >= 0.f ? orient : -orient);
                    }
                }
            } else if (top + 2 <= 64) {
                // The nearer child is pushed last, so that it is searched first.
                const int l = i + 1, r = nd.first;
                const float dl = boxDistance2(p, nodes[l].lo, nodes[l].hi);
                const float dr = boxDistance2(p, nodes[r].lo, nodes[r].hi);
                if (dl <= dr) { stack[top++] = r; stack[top++] = l; }
                else { stack[top++] = l; stack[top++] = r; }
            }
        }
        dist = sqrtf(best2);
        return found;
    }

    // Trilinear interpolation of the node values (p clamped into the grid).
    SPH_HOST_DEVICE float coarse(Vec3 p) const {
        const float fx = minOf(maxOf((p.x - origin.x) / cell, 0.f), float(nx - 1) - 1e-3f);
        const float fy = minOf(maxOf((p.y - origin.y) / cell, 0.f), float(ny - 1) - 1e-3f);
        const float fz = minOf(maxOf((p.z - origin.z) / cell, 0.f), float(nz - 1) - 1e-3f);
        const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
        const float tx = fx - ix, ty = fy - iy, tz = fz - iz;
        auto at = [&](int dx, int dy, int dz) {
            return phi[(size_t(iz + dz) * ny + (iy + dy)) * nx + (ix + dx)];
        };
        const float c00 = at(0, 0, 0) * (1 - tx) + at(1, 0, 0) * tx;
        const float c10 = at(0, 1, 0) * (1 - tx) + at(1, 1, 0) * tx;
        const float c01 = at(0, 0, 1) * (1 - tx) + at(1, 0, 1) * tx;
        const float c11 = at(0, 1, 1) * (1 - tx) + at(1, 1, 1) * tx;
        return (c00 * (1 - ty) + c10 * ty) * (1 - tz) + (c01 * (1 - ty) + c11 * ty) * tz;
    }

    // Signed distance, positive on the fluid side.
    SPH_HOST_DEVICE float signedDistance(Vec3 p) const {
        const Vec3 hi{origin.x + cell * (nx - 1), origin.y + cell * (ny - 1),
                      origin.z + cell * (nz - 1)};
        const Vec3 q = vmin(vmax(p, origin), hi);
        const float g = coarse(q);
        const float outside = length(p - q);
        // Beyond the grid (its border is farther than B from the mesh): the sign of the border,
        // the distance grown by the way out (a bound, not the exact value).
        if (outside > 0.f) return g >= 0.f ? g + outside : g - outside;
        if (fabsf(g) >= exactBand) return g;
        float d = 0.f, side = 1.f;
        if (!exact(p, fabsf(g) + 1.7321f * cell * 1.001f + 1e-6f, d, side)) return g;
        return twoSided ? d : side * d;
    }
};

}  // namespace orilla
