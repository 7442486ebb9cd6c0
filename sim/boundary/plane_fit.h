// The wall planes near a point, fitted to the boundary samples (docs/baselines.md, "The planes"):
// the walls given as particles, as the paper has all four methods. For each surface id (a box
// face, a mesh face group) with samples within the support of p, the W-weighted least-squares
// plane of its samples within a support of the one nearest to p (the foot): its normal the eigenvector of the smallest eigenvalue of their
// W-weighted position covariance (inverse iteration from the mean direction, which also settles
// the degenerate cases: one sample, one row of samples, the 2-D plane), oriented against the
// W-weighted mean of the directions from p to the samples (flipped for a particle behind the
// surface: the only use of the exact geometry here), through their W-weighted centroid. The
// nearest three distinct planes are kept (a plane coinciding with a nearer one is dropped).
// On a box face the samples lie on the plane and the fit is that plane.
#pragma once

#include "sim/boundary/boundary_set.h"
#include "sim/kernel.h"

namespace orilla {

struct FittedPlanes {
    static constexpr int kMax = 3;
    int count = 0;
    Vec4 plane[kMax];     // (n into the fluid, c): phi(x) = n.x - c
    int boundary[kMax] = {-1, -1, -1};  // the boundary id of the plane's samples
};

// x <- (C + eps I)^-1 x for a symmetric 3 x 3 C = (xx, xy, xz, yy, yz, zz), by its adjugate.
SPH_HOST_DEVICE inline Vec3 solveSymmetric(const float c[6], float eps, Vec3 x) {
    const float a = c[0] + eps, b = c[1], d = c[2], e = c[3] + eps, f = c[4], g = c[5] + eps;
    const float A = e * g - f * f, B = d * f - b * g, D = b * f - d * e;
    const float E = a * g - d * d, F = b * d - a * f, G = a * e - b * b;
    const float det = a * A + b * B + d * D;
    if (!(fabsf(det) > 0.f)) return x;
    return Vec3{A * x.x + B * x.y + D * x.z, B * x.x + E * x.y + F * x.z, D * x.x + F * x.y + G * x.z} / det;
}

SPH_HOST_DEVICE inline FittedPlanes fitPlanes(const BoundaryView& wall, const CubicSpline& kernel,
                                             Vec3 p, bool flat) {
    struct Sums {
        int id = -1, boundary = -1;
        float w = 0, s[6] = {0, 0, 0, 0, 0, 0};
        Vec3 x, d;
        Vec3 nearest;           // the surface's sample nearest to p, relative to p
        float nearest2 = kHuge;
    };
    // Up to six surfaces accumulate (a mesh's faces can lie on a tank's walls: a ramp's bottom on
    // the floor, its sides on the y walls); the nearest three distinct planes are kept.
    constexpr int kSlots = 6;
    Sums acc[kSlots];
    // Pass 1: the surfaces within the support of p, the mean direction to each (its orientation)
    // and its nearest sample (the foot of the fit).
    wall.grid.forEachNeighbor(p, kernel.supportRadius2, [&](int k, Vec3 rik, float r2) {
        const float r = sqrtf(r2);
        // Each surface the sample lies on (an edge sample counts for both faces).
        forEachSurfaceOf(wall.surfaceId[k], wall.alsoSurfaces[k], [&](int id) {
            int slot = -1;
            for (int a = 0; a < kSlots && slot < 0; ++a)
                if (acc[a].id == id || acc[a].id < 0) slot = a;
            if (slot < 0) return;  // a seventh surface within the support
            Sums& S = acc[slot];
            S.id = id;
            S.boundary = wall.boundaryId[k];
            if (r > 0.f) S.d -= rik / r;  // rik = p - x_k: the direction from p to the sample is -rik
            if (r2 < S.nearest2) S.nearest2 = r2, S.nearest = rik * -1.f;
        });
    });
    // Pass 2: each plane fitted to its surface's samples within a support of the foot, not of p:
    // a particle near the rim of its support sees one or two samples of a wall, whose "plane"
    // tilts towards it (one sample: the direction to it), and the ghosts mirrored across a
    // tilted floor blew the 3-D dam break up (docs/baselines.md, "The planes"). Around the foot
    // the samples cover a whole disc. Moments about p: the covariance of samples at |x| ~ 1 m
    // from the origin would lose its small eigenvalue to rounding (x^2 - c^2 in float).
    for (int a = 0; a < kSlots; ++a) {
        Sums& S = acc[a];
        if (S.id < 0) continue;
        const Vec3 foot = p + S.nearest;
        wall.grid.forEachNeighbor(foot, kernel.supportRadius2, [&](int k, Vec3 rfk, float r2) {
            const float w = kernel.W(sqrtf(r2));
            const Vec3 x = S.nearest - rfk;  // x_k - p
            bool on = false;
            forEachSurfaceOf(wall.surfaceId[k], wall.alsoSurfaces[k], [&](int id) { on = on || id == S.id; });
            if (!on) return;
            S.w += w;
            S.x += x * w;
            S.s[0] += w * x.x * x.x, S.s[1] += w * x.x * x.y, S.s[2] += w * x.x * x.z;
            S.s[3] += w * x.y * x.y, S.s[4] += w * x.y * x.z, S.s[5] += w * x.z * x.z;
        });
    }
    Vec4 planes[kSlots];
    float distance[kSlots];
    int boundaries[kSlots], fits = 0;
    for (int a = 0; a < kSlots; ++a) {
        const Sums& S = acc[a];
        if (S.id < 0 || !(S.w > 0.f)) continue;
        const Vec3 q = S.x / S.w;  // the centroid relative to p
        const float cov[6] = {S.s[0] / S.w - q.x * q.x, S.s[1] / S.w - q.x * q.y, S.s[2] / S.w - q.x * q.z,
                              S.s[3] / S.w - q.y * q.y, S.s[4] / S.w - q.y * q.z, S.s[5] / S.w - q.z * q.z};
        Vec3 m = S.d * -1.f;  // into the fluid
        if (flat) m.y = 0.f;
        float len = length(m);
        if (!(len > 0.f)) continue;
        Vec3 n = m / len;
        // One sample (or samples at one point): the covariance is rounding noise, and the plane
        // is the direction to the sample (baselines.md).
        const float trace = cov[0] + cov[3] + cov[5];
        const bool spread = trace > 1e-6f * kernel.supportRadius2;
        const float eps = 1e-4f * trace;
        for (int it = 0; it < 4 && spread; ++it) {
            n = solveSymmetric(cov, eps, n);
            if (flat) n.y = 0.f;
            len = length(n);
            if (!(len > 0.f)) break;
            n = n / len;
        }
        // A particle behind the wall (phi < 0 of the samples' own surface: a penetrating one) sees
        // the samples from the solid side: the mean direction points out of the fluid there.
        const bool behind = wall.surfaces.items[S.boundary].signedDistance(p) < 0.f;
        if ((dot(n, m) < 0.f) != behind) n = n * -1.f;
        planes[fits] = Vec4{n.x, n.y, n.z, dot(n, p + q)};
        distance[fits] = dot(n, q) * -1.f;  // phi(p) = n.p - c = -n.q
        boundaries[fits] = S.boundary;
        ++fits;
    }
    // The nearest first; a plane that coincides with a nearer one (a mesh face on a tank wall) is
    // dropped: its images would be counted twice.
    FittedPlanes out;
    const float same = 1e-3f * kernel.supportRadius;
    for (int taken = 0; taken < fits && out.count < FittedPlanes::kMax; ++taken) {
        int best = -1;
        for (int a = 0; a < fits; ++a)
            if (boundaries[a] != -2 && (best < 0 || distance[a] < distance[best])) best = a;
        if (best < 0) break;
        const Vec4 pl = planes[best];
        bool duplicate = false;
        for (int b = 0; b < out.count; ++b)
            duplicate = duplicate || (dot(xyz(out.plane[b]), xyz(pl)) > 0.999f && fabsf(out.plane[b].w - pl.w) < same);
        if (!duplicate) {
            out.plane[out.count] = pl;
            out.boundary[out.count] = boundaries[best];
            ++out.count;
        }
        boundaries[best] = -2;  // taken
    }
    return out;
}

}  // namespace orilla
