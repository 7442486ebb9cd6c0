#include "sim/mesh/mesh_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/core/parallel.h"

namespace orilla::mesh {

namespace {

Vec3 normalized(Vec3 v) {
    const float l = length(v);
    return l > 0 ? v / l : Vec3{0, 0, 1};
}

float angleAt(Vec3 p, Vec3 a, Vec3 b) {
    const Vec3 u = normalized(a - p), v = normalized(b - p);
    return std::acos(std::clamp(dot(u, v), -1.f, 1.f));
}

struct BvhBuilder {
    std::vector<int>& order;
    const std::vector<MeshTriangle>& tris;
    std::vector<Vec3> centroid;
    std::vector<BvhNode> nodes;

    int build(int begin, int end) {
        const int self = static_cast<int>(nodes.size());
        nodes.emplace_back();
        Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
        Vec3 clo = lo, chi = hi;
        for (int i = begin; i < end; ++i) {
            const MeshTriangle& t = tris[order[i]];
            lo = vmin(lo, vmin(t.a, vmin(t.b, t.c)));
            hi = vmax(hi, vmax(t.a, vmax(t.b, t.c)));
            clo = vmin(clo, centroid[order[i]]);
            chi = vmax(chi, centroid[order[i]]);
        }
        nodes[self].lo = lo;
        nodes[self].hi = hi;
        if (end - begin <= 4) {
            nodes[self].first = begin;
            nodes[self].count = end - begin;
            return self;
        }
        // Median split on the longest axis of the centroids; ties broken by index, so that the
        // tree (and every query) is the same on every run.
        const Vec3 e = chi - clo;
        const int axis = e.x >= e.y && e.x >= e.z ? 0 : (e.y >= e.z ? 1 : 2);
        const int mid = (begin + end) / 2;
        std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                         [&](int a, int b) {
                             const float ca = component(centroid[a], axis),
                                         cb = component(centroid[b], axis);
                             return ca != cb ? ca < cb : a < b;
                         });
        build(begin, mid);  // = self + 1
        const int right = build(mid, end);
        nodes[self].first = right;
        nodes[self].count = 0;
        return self;
    }
};

}  // namespace

DistanceData buildDistance(const TriMesh& mesh, const DistanceOptions& o) {
    const int nt = static_cast<int>(mesh.triangles.size());
    const int nv = static_cast<int>(mesh.vertices.size());
    std::vector<MeshTriangle> tris(nt);
    std::vector<Vec3> vertexNormal(nv);
    for (int t = 0; t < nt; ++t) {
        const auto& ix = mesh.triangles[t];
        MeshTriangle& tr = tris[t];
        tr.a = mesh.vertices[ix[0]];
        tr.b = mesh.vertices[ix[1]];
        tr.c = mesh.vertices[ix[2]];
        tr.n = normalized(cross(tr.b - tr.a, tr.c - tr.a));
        // Angle-weighted vertex pseudo-normals [Thuermer & Wuethrich 1998; Baerentzen & Aanaes 2005].
        vertexNormal[ix[0]] += tr.n * angleAt(tr.a, tr.b, tr.c);
        vertexNormal[ix[1]] += tr.n * angleAt(tr.b, tr.c, tr.a);
        vertexNormal[ix[2]] += tr.n * angleAt(tr.c, tr.a, tr.b);
    }
    // Edge pseudo-normals: the sum of the incident face normals; open edges mark their vertices.
    struct Use {
        uint64_t key;
        int tri, slot;
        bool operator<(const Use& u) const { return key != u.key ? key < u.key : tri < u.tri; }
    };
    std::vector<Use> uses;
    uses.reserve(3 * size_t(nt));
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
            uses.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), t, k});
        }
    std::sort(uses.begin(), uses.end());
    std::vector<char> openVertex(nv, 0);
    for (size_t i = 0; i < uses.size();) {
        size_t j = i;
        Vec3 sum;
        while (j < uses.size() && uses[j].key == uses[i].key) sum += tris[uses[j++].tri].n;
        for (size_t k = i; k < j; ++k) {
            MeshTriangle& tr = tris[uses[k].tri];
            tr.ne[uses[k].slot] = normalized(sum);
            if (j - i == 1) {
                tr.open |= 1u << uses[k].slot;
                openVertex[uses[i].key >> 32] = 1;
                openVertex[uses[i].key & 0xffffffffu] = 1;
            }
        }
        i = j;
    }
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            tris[t].nv[k] = normalized(vertexNormal[mesh.triangles[t][k]]);
            if (openVertex[mesh.triangles[t][k]]) tris[t].open |= 1u << (3 + k);
        }

    DistanceData out;
    std::vector<int> order(nt);
    for (int t = 0; t < nt; ++t) order[t] = t;
    BvhBuilder bvh{order, tris, std::vector<Vec3>(nt), {}};
    for (int t = 0; t < nt; ++t) bvh.centroid[t] = (tris[t].a + tris[t].b + tris[t].c) / 3.f;
    bvh.nodes.reserve(2 * size_t(nt) / 4 + 8);
    bvh.build(0, nt);
    out.nodes = std::move(bvh.nodes);
    out.tris.resize(nt);
    for (int i = 0; i < nt; ++i) out.tris[i] = tris[order[i]];

    // Coarse grid.
    Vec3 lo = out.nodes[0].lo, hi = out.nodes[0].hi;
    const Vec3 ext = hi - lo;
    const float maxExt = std::max({ext.x, ext.y, ext.z});
    // Coarse: the grid only answers "far from the surface"; near it the BVH does (bbox/32 keeps
    // the host build of a 1M-triangle mesh around a second).
    float c = std::max(maxExt / 32.f, o.cellHint);
    MeshField& f = out.params;
    f.twoSided = o.twoSided;
    f.orient = o.obstacle ? 1.f : -1.f;
    size_t count = 0;
    for (;;) {
        f.exactBand = std::max(o.exactBand, 1.7321f * c * 1.01f);
        const float B = f.exactBand + 2.f * c, margin = B + c;
        f.cell = c;
        f.origin = lo - Vec3{margin, margin, margin};
        f.nx = static_cast<int>(std::ceil((ext.x + 2 * margin) / c)) + 1;
        f.ny = static_cast<int>(std::ceil((ext.y + 2 * margin) / c)) + 1;
        f.nz = static_cast<int>(std::ceil((ext.z + 2 * margin) / c)) + 1;
        count = size_t(f.nx) * f.ny * f.nz;
        if (count <= (size_t(1) << 23)) break;  // at most 8M nodes (32 MB)
        c *= 1.25f;
    }
    const float B = f.exactBand + 2.f * c;
    out.phi.assign(count, std::numeric_limits<float>::quiet_NaN());
    const MeshField host = out.field();
    float* phi = out.phi.data();
    const MeshField params = f;
    parallelFor(Backend::Cpu, "mesh_sdf_grid", static_cast<int>(count), [=](int i) {
        const int ix = i % params.nx, iy = (i / params.nx) % params.ny, iz = i / (params.nx * params.ny);
        const Vec3 p{params.origin.x + ix * params.cell, params.origin.y + iy * params.cell,
                     params.origin.z + iz * params.cell};
        float d = 0, side = 1;
        if (host.exact(p, B, d, side)) phi[i] = params.twoSided ? d : side * d;
    });
    // Nodes farther than B from the mesh: the sign of the nearest known node, spread breadth
    // first (a region away from the surface has one side).
    std::vector<int> queue;
    queue.reserve(count);
    for (size_t i = 0; i < count; ++i)
        if (!std::isnan(phi[i])) queue.push_back(static_cast<int>(i));
    for (size_t q = 0; q < queue.size(); ++q) {
        const int i = queue[q];
        const int ix = i % f.nx, iy = (i / f.nx) % f.ny, iz = i / (f.nx * f.ny);
        const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
        for (const auto& d : nb) {
            const int jx = ix + d[0], jy = iy + d[1], jz = iz + d[2];
            if (jx < 0 || jy < 0 || jz < 0 || jx >= f.nx || jy >= f.ny || jz >= f.nz) continue;
            const size_t j = (size_t(jz) * f.ny + jy) * f.nx + jx;
            if (!std::isnan(phi[j])) continue;
            phi[j] = phi[i] >= 0 ? B : -B;
            queue.push_back(static_cast<int>(j));
        }
    }
    for (float& v : out.phi) v = std::clamp(v, -B, B);
    return out;
}

}  // namespace orilla::mesh
