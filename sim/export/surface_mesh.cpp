#include "sim/export/surface_mesh.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/core/memory.h"
#include "sim/core/parallel.h"
#include "sim/grid.h"
#include "sim/kernel.h"
#include "sim/simulation.h"

namespace orilla {

static_assert(std::endian::native == std::endian::little, "the PLY is written as it lies in memory");

// [SECTION] the grid and its tetrahedra ----------------------------------------------------------

// The node grid: node (i, j, k) at origin + cell * (i, j, k), index (k * ny + j) * nx + i.
struct NodeGrid {
    Vec3 origin;
    float cell = 1;
    int nx = 0, ny = 0, nz = 0;
    SPH_HOST_DEVICE int index(int i, int j, int k) const { return (k * ny + j) * nx + i; }
    SPH_HOST_DEVICE Vec3 at(int i, int j, int k) const {
        return Vec3{origin.x + cell * i, origin.y + cell * j, origin.z + cell * k};
    }
};

// A cell corner as bits (x = 1, y = 2, z = 4). The six Kuhn tetrahedra: the paths 0 -> e_a ->
// e_a + e_b -> 7 over the permutations (a, b, c) of the axes, each listed with a positive
// orientation (an odd permutation's last two corners swapped). Along every tetrahedron edge one
// corner's bits contain the other's, so the edge is a grid edge from the smaller corner in one of
// seven directions (the bits of the difference): the vertices are stored per node and direction.
struct KuhnTets {
    int corner[6][4];
};
SPH_INLINE KuhnTets kuhnTets() {
    return KuhnTets{{{0, 1, 3, 7}, {0, 1, 7, 5}, {0, 2, 7, 3}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 7, 6}}};
}

SPH_INLINE int popcount7(unsigned m) {
    int c = 0;
    for (int b = 0; b < 7; ++b) c += (m >> b) & 1u;
    return c;
}

// The vertex of the edge between corners u and w of the cell at node (i, j, k).
SPH_INLINE uint32_t edgeVertex(const NodeGrid& g, const unsigned char* mask, const int* offset, int i, int j,
                               int k, int u, int w) {
    const int lo = (u & w) == u ? u : w;
    const int dir = (u ^ w) - 1;  // 0..6: the direction's bits minus one
    const int node = g.index(i + (lo & 1), j + ((lo >> 1) & 1), k + ((lo >> 2) & 1));
    return static_cast<uint32_t>(offset[node] + popcount7(mask[node] & ((1u << dir) - 1u)));
}

// Parity of the permutation that takes the tetrahedron's listing to `order` (positions 0..3).
SPH_INLINE int parity(const int order[4]) {
    int inversions = 0;
    for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) inversions += order[a] > order[b];
    return inversions & 1;
}

// The triangles of one tetrahedron (0, 1 or 2) as vertex triples, wound counter-clockwise seen
// from outside. `inside` flags the corners (listing order). A tetrahedron listed with positive
// orientation (c0, c1, c2, c3): the triangle on the edges from c0 to c1, c2, c3 faces away from
// c0 (det(p1, p2, p3) > 0 for p_k on those edges). So, with the corners reordered as (inside...,
// outside...) and that order's parity fixed by swapping the last two: one inside corner i:
// (i|a, i|b, i|c) faces away from i, outward; one outside corner o: (o|a, o|c, o|b) faces o;
// two and two (i0, i1, o0, o1): the quad i0|o0, i0|o1, i1|o1, i1|o0 (adjacent edges share a
// face), split into two triangles facing the outside pair.
template <class Emit>
SPH_HOST_DEVICE void tetTriangles(const int corner[4], const bool inside[4], Emit&& emit) {
    int order[4], nin = 0;
    for (int c = 0; c < 4; ++c)
        if (inside[c]) order[nin++] = c;
    for (int c = 0, o = nin; c < 4; ++c)
        if (!inside[c]) order[o++] = c;
    if (nin == 0 || nin == 4) return;
    if (parity(order)) {  // make it even by swapping two corners on the same side
        const int s = nin == 3 ? 0 : 2;
        const int t = order[s];
        order[s] = order[s + 1];
        order[s + 1] = t;
    }
    const int a = corner[order[0]], b = corner[order[1]], c = corner[order[2]], d = corner[order[3]];
    if (nin == 1) {
        emit(a, b, a, c, a, d);
    } else if (nin == 3) {
        // (a, b, c, d) even with d outside; (d, a, b, c) is odd: (d|a, d|b, d|c) faces d.
        emit(d, a, d, b, d, c);
    } else {
        emit(a, c, a, d, b, d);
        emit(a, c, b, d, b, c);
    }
}

// The eight corners of the cell at node (i, j, k): inside (c > iso) or not.
SPH_INLINE void cellInside(const NodeGrid& g, const float* field, float iso, int i, int j, int k,
                           bool in[8]) {
    for (int c = 0; c < 8; ++c)
        in[c] = field[g.index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))] > iso;
}

// [SECTION] extraction ------------------------------------------------------------------------

namespace {

struct Bounds {
    Vec3 lo, hi;
};

// Exclusive prefix sum of counts in place (on the host: a serial, deterministic scan); the total.
int64_t exclusiveScan(Buffer<int>& counts) {
    std::vector<int> c = counts.download();
    int64_t sum = 0;
    for (int& v : c) {
        const int64_t here = v;
        v = static_cast<int>(sum);
        sum += here;
        if (sum > std::numeric_limits<int>::max())
            throw Error("surface mesh: more than 2^31 vertices or triangles; coarsen output.surface_cell");
    }
    counts.upload(c);
    return sum;
}

}  // namespace

SurfaceMesh extractSurface(Backend backend, const Vec4* positions, int n, const SurfaceParams& params) {
    SurfaceMesh mesh;
    const float dp = params.spacing;
    const float support = params.support * dp;
    const float cell = params.cell * dp;
    const float iso = params.iso;
    if (n <= 0) return mesh;

    // The particles' bounding box (min and max are exact: any reduction order gives the same).
    const Bounds none{Vec3{kHuge, kHuge, kHuge}, Vec3{-kHuge, -kHuge, -kHuge}};
    Bounds b = reduce(
        backend, "surface.bounds", n, none,
        SPH_LAMBDA(int i) {
            const Vec3 p = xyz(positions[i]);
            return isFinite(p) ? Bounds{p, p}
                               : Bounds{Vec3{kHuge, kHuge, kHuge}, Vec3{-kHuge, -kHuge, -kHuge}};
        },
        SPH_LAMBDA(Bounds x, Bounds y) {
            return Bounds{vmin(x.lo, y.lo), vmax(x.hi, y.hi)};
        });
    if (b.lo.x > b.hi.x) return mesh;  // no finite position
    if (params.clampMin.x <= params.clampMax.x) {
        const Vec3 grow{support, support, support};
        b.lo = vmax(b.lo, params.clampMin - grow);
        b.hi = vmin(b.hi, params.clampMax + grow);
        b.hi = vmax(b.hi, b.lo);
    }

    // Nodes from a support and a cell beyond the box: the two outer layers see no particle (and
    // the outermost is forced outside below), so the surface closes inside the grid.
    NodeGrid g;
    g.cell = cell;
    const float margin = support + cell;
    g.origin = b.lo - Vec3{margin, margin, margin};
    auto count = [&](float lo, float hi) {
        return static_cast<int>(std::ceil((hi - lo + 2 * margin) / cell)) + 1;
    };
    const double nodes = double(count(b.lo.x, b.hi.x)) * count(b.lo.y, b.hi.y) * count(b.lo.z, b.hi.z);
    if (nodes > 1.5e9)
        throw Error("surface mesh: the marching grid would need " + std::to_string(nodes) +
                    " nodes; coarsen output.surface_cell");
    g.nx = count(b.lo.x, b.hi.x);
    g.ny = count(b.lo.y, b.hi.y);
    g.nz = count(b.lo.z, b.hi.z);
    mesh.nodes[0] = g.nx, mesh.nodes[1] = g.ny, mesh.nodes[2] = g.nz;
    const int nodeCount = g.nx * g.ny * g.nz;

    // The particles sorted into a neighbour grid of support-sized cells over the same box.
    NeighborGrid search(backend, GridGeometry::make(b.lo, b.hi, support, 3, GridGeometry::CellSize::Support));
    search.build(positions, n);
    Buffer<Vec4> sorted(backend, static_cast<size_t>(n));
    gather(backend, search.order(), positions, sorted.data(), n);
    const GridView grid = search.view(sorted.data());
    const CubicSpline kernel = CubicSpline::make(support, 3);
    const float volume = dp * dp * dp;

    // Pass 1: c at every node; the outermost layer is outside whatever lies beyond the clamp box.
    // input: grid (sorted positions); output: field[node].
    Buffer<float> fieldBuf(backend, static_cast<size_t>(nodeCount));
    float* field = fieldBuf.data();
    parallelFor(
        backend, "surface.field", nodeCount, SPH_LAMBDA(int node) {
            const int i = node % g.nx, j = (node / g.nx) % g.ny, k = node / (g.nx * g.ny);
            if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) {
                field[node] = 0.f;
                return;
            }
            float sum = 0.f;
            grid.forEachNeighbor(g.at(i, j, k), kernel.supportRadius2,
                                 [&](int, Vec3, float r2) { sum += kernel.W(sqrtf(r2)); });
            field[node] = volume * sum;
        });

    // Pass 2: which of the seven edges from each node (to the node + the direction's bits) the
    // surface crosses (inside: c > iso), and how many. output: mask[node], counts[node].
    Buffer<unsigned char> maskBuf(backend, static_cast<size_t>(nodeCount));
    Buffer<int> vertexOffset(backend, static_cast<size_t>(nodeCount));
    unsigned char* mask = maskBuf.data();
    int* vcount = vertexOffset.data();
    parallelFor(
        backend, "surface.edges", nodeCount, SPH_LAMBDA(int node) {
            const int i = node % g.nx, j = (node / g.nx) % g.ny, k = node / (g.nx * g.ny);
            const bool in = field[node] > iso;
            unsigned m = 0;
            for (int d = 1; d <= 7; ++d) {
                const int i1 = i + (d & 1), j1 = j + ((d >> 1) & 1), k1 = k + ((d >> 2) & 1);
                if (i1 >= g.nx || j1 >= g.ny || k1 >= g.nz) continue;
                if ((field[g.index(i1, j1, k1)] > iso) != in) m |= 1u << (d - 1);
            }
            mask[node] = static_cast<unsigned char>(m);
            vcount[node] = popcount7(m);
        });
    const int64_t vertexCount = exclusiveScan(vertexOffset);
    const int* voffset = vertexOffset.data();

    // Pass 3: the vertices, each edge's crossing interpolated from its lower node.
    // input: field, mask, voffset; output: vertices[voffset[node] + rank of the edge].
    Buffer<Vec4> vertexBuf(backend, static_cast<size_t>(vertexCount));
    Vec4* vertices = vertexBuf.data();
    parallelFor(
        backend, "surface.vertices", nodeCount, SPH_LAMBDA(int node) {
            const unsigned m = mask[node];
            if (!m) return;
            const int i = node % g.nx, j = (node / g.nx) % g.ny, k = node / (g.nx * g.ny);
            const Vec3 p = g.at(i, j, k);
            const float f0 = field[node];
            int slot = voffset[node];
            for (int d = 1; d <= 7; ++d) {
                if (!(m & (1u << (d - 1)))) continue;
                const int i1 = i + (d & 1), j1 = j + ((d >> 1) & 1), k1 = k + ((d >> 2) & 1);
                const float f1 = field[g.index(i1, j1, k1)];
                const float t = (iso - f0) / (f1 - f0);  // f0 and f1 lie on either side of iso
                const Vec3 q = g.at(i1, j1, k1);
                vertices[slot++] = toVec4(p + (q - p) * t);
            }
        });

    // Pass 4: triangles per cell (the cell at node (i, j, k) spans to (i + 1, j + 1, k + 1)).
    Buffer<int> triangleOffset(backend, static_cast<size_t>(nodeCount));
    int* tcount = triangleOffset.data();
    parallelFor(
        backend, "surface.count", nodeCount, SPH_LAMBDA(int node) {
            const int i = node % g.nx, j = (node / g.nx) % g.ny, k = node / (g.nx * g.ny);
            tcount[node] = 0;
            if (i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) return;
            bool in[8];
            cellInside(g, field, iso, i, j, k, in);
            const KuhnTets tets = kuhnTets();
            int count = 0;
            for (int t = 0; t < 6; ++t) {
                bool tin[4];
                for (int c = 0; c < 4; ++c) tin[c] = in[tets.corner[t][c]];
                tetTriangles(tets.corner[t], tin, [&](int, int, int, int, int, int) { ++count; });
            }
            tcount[node] = count;
        });
    const int64_t triangleCount = exclusiveScan(triangleOffset);
    const int* toffset = triangleOffset.data();

    // Pass 5: the triangles' vertex indices, in cell and tetrahedron order.
    Buffer<uint32_t> triangleBuf(backend, static_cast<size_t>(3 * triangleCount));
    uint32_t* tris = triangleBuf.data();
    parallelFor(
        backend, "surface.triangles", nodeCount, SPH_LAMBDA(int node) {
            const int i = node % g.nx, j = (node / g.nx) % g.ny, k = node / (g.nx * g.ny);
            if (i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) return;
            bool in[8];
            cellInside(g, field, iso, i, j, k, in);
            const KuhnTets tets = kuhnTets();
            int slot = 3 * toffset[node];
            for (int t = 0; t < 6; ++t) {
                bool tin[4];
                for (int c = 0; c < 4; ++c) tin[c] = in[tets.corner[t][c]];
                tetTriangles(tets.corner[t], tin, [&](int a0, int a1, int b0, int b1, int c0, int c1) {
                    tris[slot++] = edgeVertex(g, mask, voffset, i, j, k, a0, a1);
                    tris[slot++] = edgeVertex(g, mask, voffset, i, j, k, b0, b1);
                    tris[slot++] = edgeVertex(g, mask, voffset, i, j, k, c0, c1);
                });
            }
        });

    // Pass 6: normals from the field's gradient at each vertex, -grad c / |grad c| (c falls
    // outward), grad c = V sum_j dW/dr (x - x_j) / r.
    Buffer<Vec4> normalBuf(backend, static_cast<size_t>(vertexCount));
    Vec4* normals = normalBuf.data();
    parallelFor(
        backend, "surface.normals", static_cast<int>(vertexCount), SPH_LAMBDA(int v) {
            const Vec3 x = xyz(vertices[v]);
            Vec3 grad{};
            grid.forEachNeighbor(x, kernel.supportRadius2,
                                 [&](int, Vec3 rij, float r2) { grad += kernel.gradW(rij, sqrtf(r2)); });
            const float len = length(grad);
            normals[v] = len > 0.f ? toVec4(grad * (-1.f / len)) : Vec4{};
        });

    const std::vector<Vec4> xv = vertexBuf.download(), nv = normalBuf.download();
    mesh.vertices.resize(xv.size());
    mesh.normals.resize(nv.size());
    for (size_t v = 0; v < xv.size(); ++v) {
        mesh.vertices[v] = xyz(xv[v]);
        mesh.normals[v] = xyz(nv[v]);
    }
    mesh.triangles = triangleBuf.download();
    return mesh;
}

SurfaceParams surfaceParamsOf(const Simulation& sim) {
    const SceneDesc& s = sim.scene();
    SurfaceParams p;
    p.spacing = s.fluid.spacing;
    p.cell = static_cast<float>(s.output.surfaceCell);
    p.support = static_cast<float>(s.output.surfaceSupport);
    p.iso = static_cast<float>(s.output.surfaceIso);
    p.clampMin = sim.derived().domain.min;
    p.clampMax = sim.derived().domain.max;
    return p;
}

SurfaceMesh fluidSurface(Simulation& sim) {
    if (sim.scene().dimension != 3) throw Error("surface mesh: a 3-D scene only (this one is 2-D)");
    const FluidView f = sim.fluidView();
    SurfaceMesh mesh = extractSurface(sim.backend(), f.x, f.n, surfaceParamsOf(sim));
    mesh.time = sim.time();
    mesh.step = sim.stepIndex();
    return mesh;
}

// [SECTION] files -----------------------------------------------------------------------------

namespace {
std::string comment(const SurfaceMesh& m, const SurfaceParams& p) {
    char line[320];
    std::snprintf(line, sizeof(line),
                  "orilla surface: time %.17g s, step %ld; colour field iso %g, kernel support %g "
                  "spacings, cell %g spacings, spacing %g m",
                  m.time, m.step, p.iso, p.support, p.cell, p.spacing);
    return line;
}
}  // namespace

void writeSurfacePly(const std::string& path, const SurfaceMesh& m, const SurfaceParams& p) {
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment " + comment(m, p) + "\n";
    char line[128];
    std::snprintf(line, sizeof(line), "element vertex %zu\n", m.vertices.size());
    out += line;
    out +=
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n";
    std::snprintf(line, sizeof(line), "element face %zu\n", m.triangleCount());
    out += line;
    out += "property list uchar uint vertex_indices\nend_header\n";
    const size_t header = out.size();
    out.resize(header + m.vertices.size() * 24 + m.triangleCount() * 13);
    char* dst = out.data() + header;
    for (size_t v = 0; v < m.vertices.size(); ++v) {
        std::memcpy(dst, &m.vertices[v], 12);
        std::memcpy(dst + 12, &m.normals[v], 12);
        dst += 24;
    }
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        *dst++ = 3;
        std::memcpy(dst, &m.triangles[3 * t], 12);
        dst += 12;
    }
    writeFileAtomic(path, out);
}

void writeSurfaceObj(const std::string& path, const SurfaceMesh& m, const SurfaceParams& p) {
    std::string out = "# " + comment(m, p) + "\n";
    out.reserve(out.size() + m.vertices.size() * 80 + m.triangleCount() * 40);
    char line[160];
    for (const Vec3& v : m.vertices) {
        std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", v.x, v.y, v.z);
        out += line;
    }
    for (const Vec3& n : m.normals) {
        std::snprintf(line, sizeof(line), "vn %.9g %.9g %.9g\n", n.x, n.y, n.z);
        out += line;
    }
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        const uint32_t a = m.triangles[3 * t] + 1, b = m.triangles[3 * t + 1] + 1,
                       c = m.triangles[3 * t + 2] + 1;
        std::snprintf(line, sizeof(line), "f %u//%u %u//%u %u//%u\n", a, a, b, b, c, c);
        out += line;
    }
    writeFileAtomic(path, out);
}

}  // namespace orilla
