// Boundary samples on a triangle mesh (docs/meshes.md, "Sampling"): corners, then sharp and open
// edges at most `spacing` apart, then the faces by a two-pass greedy thinning of a dense
// candidate lattice, so that every point of the surface lies within 0.75 x spacing of a sample.
// Single-threaded greedy in a fixed order: the same samples at any thread count.
#pragma once

#include <vector>

#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_distance.h"

namespace orilla::mesh {

constexpr int kSamplerVersion = 1;  // part of the cache key: bump when the samples change

struct SampleOptions {
    float spacing = 0.f;
    // Distance behind the surface: into the solid (obstacle: inwards; container: outwards).
    float offset = 0.f;
    bool obstacle = true;
    float featureAngleDeg = 30.f;  // edges sharper than this are sampled and separate surface ids
};

struct SurfaceSamples {
    std::vector<Vec3> position;
    std::vector<int> surface;  // the face group of each sample (0 .. groups - 1)
    int groups = 0;
    size_t corners = 0, edgeSamples = 0, faceSamples = 0;
    size_t thinned = 0;  // samples whose offset was shortened where the part is thinner
};

// Groups of triangles connected across manifold edges no sharper than `angleDeg`.
std::vector<int> surfaceGroups(const TriMesh& m, float angleDeg, int& groups);

// `distance` (may be null when offset is 0): shortens the offset where the solid is thinner
// than twice of it, so that no sample lands outside the solid.
SurfaceSamples sampleSurface(const TriMesh& m, const SampleOptions& o, const MeshField* distance);

struct Coverage {
    double largestGap = 0;  // the largest distance from a test point to its nearest sample
    Vec3 where;
    size_t testPoints = 0;
    double meanNearestSpacing = 0;  // mean distance from a sample to its nearest other sample
};
// Test points on a lattice of edge <= testSpacing on every triangle, each displaced by `offset`
// along its face normal into the solid (`obstacle` as in SampleOptions).
Coverage checkCoverage(const TriMesh& m, const std::vector<Vec3>& samples, float spacing,
                       float testSpacing, float offset = 0.f, bool obstacle = true);

// A uniform grid over points for radius queries (the sampler, the coverage check).
class PointGrid {
public:
    PointGrid(Vec3 lo, Vec3 hi, float cell);
    void insert(Vec3 p, int id);
    // Calls f(id) for every point in the cells overlapping the ball (p, r); stops when f returns true.
    template <class F>
    bool any(Vec3 p, float r, F f) const {
        const int x0 = cellOf(p.x - r, 0), x1 = cellOf(p.x + r, 0);
        const int y0 = cellOf(p.y - r, 1), y1 = cellOf(p.y + r, 1);
        const int z0 = cellOf(p.z - r, 2), z1 = cellOf(p.z + r, 2);
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x)
                    for (int i = m_head[(size_t(z) * m_n[1] + y) * m_n[0] + x]; i >= 0; i = m_next[i])
                        if (f(m_ids[i])) return true;
        return false;
    }
    // The nearest point within maxR (index, or -1).
    int nearest(Vec3 p, float maxR, const std::vector<Vec3>& pts, float& dist) const;

private:
    Vec3 m_lo;
    float m_cell;
    int m_n[3];
    std::vector<int> m_head, m_next, m_ids;
    int cellOf(float v, int axis) const;
};

}  // namespace orilla::mesh
