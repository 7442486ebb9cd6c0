#include "sim/mesh/mesh_sampler.h"

#include <algorithm>
#include <cmath>

#include "sim/core/error.h"

namespace orilla::mesh {

// ---------------------------------------------------------------------------------------------
// PointGrid

PointGrid::PointGrid(Vec3 lo, Vec3 hi, float cell) : m_lo(lo), m_cell(cell) {
    for (;;) {
        size_t total = 1;
        for (int a = 0; a < 3; ++a) {
            m_n[a] = std::max(1, static_cast<int>(std::ceil((component(hi, a) - component(lo, a)) / m_cell)) + 1);
            total *= m_n[a];
        }
        if (total <= (size_t(1) << 24)) break;
        m_cell *= 1.5f;  // larger cells still answer every query (they only hold more points)
    }
    m_head.assign(size_t(m_n[0]) * m_n[1] * m_n[2], -1);
}

int PointGrid::cellOf(float v, int axis) const {
    const float f = (v - component(m_lo, axis)) / m_cell;
    return std::clamp(static_cast<int>(std::floor(f)), 0, m_n[axis] - 1);
}

void PointGrid::insert(Vec3 p, int id) {
    const size_t c = (size_t(cellOf(p.z, 2)) * m_n[1] + cellOf(p.y, 1)) * m_n[0] + cellOf(p.x, 0);
    m_next.push_back(m_head[c]);
    m_ids.push_back(id);
    m_head[c] = static_cast<int>(m_ids.size() - 1);
}

int PointGrid::nearest(Vec3 p, float maxR, const std::vector<Vec3>& pts, float& dist) const {
    int best = -1;
    float best2 = maxR * maxR;
    any(p, maxR, [&](int id) {
        const float d2 = length2(pts[id] - p);
        if (d2 < best2 || (d2 == best2 && best >= 0 && id < best)) best2 = d2, best = id;
        return false;
    });
    dist = std::sqrt(best2);
    return best;
}

// ---------------------------------------------------------------------------------------------
// Surface groups and features

namespace {

Vec3 unit(Vec3 v) {
    const float l = length(v);
    return l > 0 ? v / l : Vec3{0, 0, 1};
}

struct Edge {
    uint64_t key;
    int tri, slot;
    bool operator<(const Edge& e) const { return key != e.key ? key < e.key : tri < e.tri; }
};

std::vector<Edge> sortedEdges(const TriMesh& m) {
    std::vector<Edge> e;
    e.reserve(3 * m.triangles.size());
    for (int t = 0; t < static_cast<int>(m.triangles.size()); ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
            e.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), t, k});
        }
    std::sort(e.begin(), e.end());
    return e;
}

std::vector<Vec3> faceNormals(const TriMesh& m) {
    std::vector<Vec3> n(m.triangles.size());
    for (size_t t = 0; t < n.size(); ++t) {
        const auto& ix = m.triangles[t];
        n[t] = unit(cross(m.vertices[ix[1]] - m.vertices[ix[0]], m.vertices[ix[2]] - m.vertices[ix[0]]));
    }
    return n;
}

int findRoot(std::vector<int>& parent, int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
}

}  // namespace

std::vector<int> surfaceGroups(const TriMesh& m, float angleDeg, int& groups) {
    const int nt = static_cast<int>(m.triangles.size());
    const std::vector<Vec3> n = faceNormals(m);
    const std::vector<Edge> edges = sortedEdges(m);
    const float cosLimit = std::cos(angleDeg * 3.14159265f / 180.f);
    std::vector<int> parent(nt);
    for (int t = 0; t < nt; ++t) parent[t] = t;
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j].key == edges[i].key) ++j;
        if (j - i == 2 && dot(n[edges[i].tri], n[edges[i + 1].tri]) >= cosLimit) {
            const int a = findRoot(parent, edges[i].tri), b = findRoot(parent, edges[i + 1].tri);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the lowest triangle is the root
        }
        i = j;
    }
    // Ids in order of each group's first triangle.
    std::vector<int> id(nt, -1), rootId(nt, -1);
    groups = 0;
    for (int t = 0; t < nt; ++t) {
        const int r = findRoot(parent, t);
        if (rootId[r] < 0) rootId[r] = groups++;
        id[t] = rootId[r];
    }
    return id;
}

// ---------------------------------------------------------------------------------------------
// Sampling

SurfaceSamples sampleSurface(const TriMesh& m, const SampleOptions& o, const MeshField* distance) {
    if (!(o.spacing > 0)) throw Error("mesh sampling: the spacing must be positive");
    const float s = o.spacing;
    const int nt = static_cast<int>(m.triangles.size());
    SurfaceSamples out;
    const std::vector<int> group = surfaceGroups(m, o.featureAngleDeg, out.groups);
    const std::vector<Vec3> fn = faceNormals(m);
    const std::vector<Edge> edges = sortedEdges(m);
    const float cosLimit = std::cos(o.featureAngleDeg * 3.14159265f / 180.f);

    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (const Vec3& v : m.vertices) lo = vmin(lo, v), hi = vmax(hi, v);
    PointGrid grid(lo, hi, s);
    std::vector<Vec3> normal;  // outward normal of each sample (its offset direction and the
                               // compatibility test of the face passes)
    // Offset length / offset: at an edge or corner the sample moves along the mean normal d far
    // enough to lie `offset` from every incident face plane, 1 / min_i (d . n_i) — what
    // sampleBox does for a box (a corner moves offset * sqrt 3 along the diagonal).
    std::vector<float> stretch;
    auto add = [&](Vec3 p, Vec3 n, int surface, float k = 1.f) {
        grid.insert(p, static_cast<int>(out.position.size()));
        out.position.push_back(p);
        out.surface.push_back(surface);
        normal.push_back(n);
        stretch.push_back(k);
    };

    // Feature edges: open, non-manifold, or sharper than the feature angle. Their vertices are
    // the corners.
    std::vector<Vec3> vertexNormal(m.vertices.size());
    std::vector<int> vertexTri(m.vertices.size(), -1);
    // Angle-weighted (a box corner: the diagonal, whatever the triangulation of its faces).
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const int v = m.triangles[t][k];
            const Vec3 p = m.vertices[v], e1 = unit(m.vertices[m.triangles[t][(k + 1) % 3]] - p),
                       e2 = unit(m.vertices[m.triangles[t][(k + 2) % 3]] - p);
            vertexNormal[v] += fn[t] * std::acos(std::clamp(dot(e1, e2), -1.f, 1.f));
            if (vertexTri[v] < 0) vertexTri[v] = t;
        }
    std::vector<float> vertexMinDot(m.vertices.size(), 1.f);
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const int v = m.triangles[t][k];
            vertexMinDot[v] = std::min(vertexMinDot[v], dot(unit(vertexNormal[v]), fn[t]));
        }
    struct Feature {
        int a, b, tri;
        Vec3 n;
        float minDot;
    };
    std::vector<Feature> features;
    std::vector<char> corner(m.vertices.size(), 0);
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        Vec3 sum;
        while (j < edges.size() && edges[j].key == edges[i].key) sum += fn[edges[j++].tri];
        float minDot = 1.f;
        for (size_t k = i; k < j; ++k) minDot = std::min(minDot, dot(unit(sum), fn[edges[k].tri]));
        const bool sharp = j - i != 2 || dot(fn[edges[i].tri], fn[edges[i + 1].tri]) < cosLimit;
        if (sharp) {
            const int a = static_cast<int>(edges[i].key >> 32), b = static_cast<int>(edges[i].key & 0xffffffffu);
            features.push_back({a, b, edges[i].tri, unit(sum), minDot});
            corner[a] = corner[b] = 1;
        }
        i = j;
    }
    // Corners and edge points closer than 0.3 s to a kept one with a compatible normal are
    // dropped: a finely tessellated rim (an open scan) would otherwise put a sample on every
    // vertex. Coverage does not depend on them: the face passes below cover every point.
    const float featureMin = 0.3f * s;
    auto crowded = [&](Vec3 p, Vec3 n) {
        return grid.any(p, featureMin, [&](int id) {
            return dot(normal[id], n) >= 0.5f && length2(out.position[id] - p) < featureMin * featureMin;
        });
    };
    for (size_t v = 0; v < m.vertices.size(); ++v)
        if (corner[v] && !crowded(m.vertices[v], unit(vertexNormal[v]))) {
            add(m.vertices[v], unit(vertexNormal[v]), group[vertexTri[v]],
                1.f / std::max(vertexMinDot[v], 0.3f));
            ++out.corners;
        }
    for (const Feature& f : features) {
        const Vec3 a = m.vertices[f.a], b = m.vertices[f.b];
        const int n = std::max(1, static_cast<int>(std::ceil(length(b - a) / s - 1e-4f)));
        for (int k = 1; k < n; ++k) {
            const Vec3 p = a + (b - a) * (float(k) / n);
            if (crowded(p, f.n)) continue;
            add(p, f.n, group[f.tri], 1.f / std::max(f.minDot, 0.3f));
            ++out.edgeSamples;
        }
    }

    // Faces: candidates on a lattice of edge <= a on every triangle (covering radius a/sqrt 3,
    // the circumradius bound of an acute sub-triangle, half the longest edge of an obtuse one).
    // Pass 1 keeps candidates farther than `spacing` from every sample with a compatible normal
    // (about one sample per spacing^2); pass 2 adds the candidates still farther than r2.
    // Every candidate then lies within r2 of a sample, every surface point within
    // r2 + a/sqrt 3 = 0.69 s + 0.0577 s < 0.75 s.
    const float a = 0.1f * s, r2 = 0.69f * s;
    const float compatible = 0.5f;  // normals within 60°: the other side of a thin part is not
    auto faceCandidates = [&](int t, auto&& visit) {
        const auto& ix = m.triangles[t];
        const Vec3 A = m.vertices[ix[0]], B = m.vertices[ix[1]], C = m.vertices[ix[2]];
        const float longest = std::max({length(B - A), length(C - B), length(A - C)});
        const int n = std::max(1, static_cast<int>(std::ceil(longest / a)));
        for (int i = 0; i <= n; ++i)
            for (int j = 0; i + j <= n; ++j)
                visit(A + (B - A) * (float(i) / n) + (C - A) * (float(j) / n));
    };
    for (const float r : {s, r2}) {
        for (int t = 0; t < nt; ++t) {
            const Vec3 n = fn[t];
            faceCandidates(t, [&](Vec3 p) {
                const bool covered = grid.any(p, r, [&](int id) {
                    return dot(normal[id], n) >= compatible && length2(out.position[id] - p) <= r * r;
                });
                if (!covered) {
                    add(p, n, group[t]);
                    ++out.faceSamples;
                }
            });
        }
    }

    // Behind the surface: along the sample's normal into the solid. Where the solid is thinner
    // than the offset the sample would come out of the other side: halve the offset until the
    // point is at least 0.9 t inside (the exact distance to the triangles).
    if (o.offset != 0.f) {
        const float dir = o.obstacle ? -1.f : 1.f;
        for (size_t i = 0; i < out.position.size(); ++i) {
            const Vec3 p = out.position[i], d = normal[i] * dir;
            const float full = o.offset * stretch[i];
            float t = full;
            if (distance && o.offset > 0) {
                for (int k = 0; k < 12; ++k, t *= 0.5f) {
                    // distance->signedDistance is positive on the fluid side: the solid side is < 0.
                    if (distance->signedDistance(p + d * t) <= -0.9f * t / stretch[i]) break;
                }
                if (t < full) ++out.thinned;
            }
            out.position[i] = p + d * t;
        }
    }
    return out;
}

Coverage checkCoverage(const TriMesh& m, const std::vector<Vec3>& samples, float spacing,
                       float testSpacing, float offset, bool obstacle) {
    Coverage c;
    if (samples.empty()) {
        c.largestGap = INFINITY;
        return c;
    }
    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (const Vec3& p : samples) lo = vmin(lo, p), hi = vmax(hi, p);
    PointGrid grid(lo, hi, spacing);
    for (size_t i = 0; i < samples.size(); ++i) grid.insert(samples[i], static_cast<int>(i));
    const std::vector<Vec3> fn = faceNormals(m);
    const float dir = obstacle ? -1.f : 1.f;
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        const auto& ix = m.triangles[t];
        const Vec3 A = m.vertices[ix[0]], B = m.vertices[ix[1]], C = m.vertices[ix[2]];
        const float longest = std::max({length(B - A), length(C - B), length(A - C)});
        const int n = std::max(1, static_cast<int>(std::ceil(longest / testSpacing)));
        for (int i = 0; i <= n; ++i)
            for (int j = 0; i + j <= n; ++j) {
                const Vec3 p = A + (B - A) * (float(i) / n) + (C - A) * (float(j) / n) +
                               fn[t] * (dir * offset);
                ++c.testPoints;
                float r = 2 * spacing, d = 0;
                while (grid.nearest(p, r, samples, d) < 0) r *= 2;
                if (d > c.largestGap) c.largestGap = d, c.where = p;
            }
    }
    double sum = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
        float best = INFINITY;
        grid.any(samples[i], 2 * spacing, [&](int id) {
            if (id != static_cast<int>(i)) best = std::min(best, length(samples[id] - samples[i]));
            return false;
        });
        if (std::isfinite(best)) sum += best;
    }
    c.meanNearestSpacing = sum / samples.size();
    return c;
}

}  // namespace orilla::mesh
