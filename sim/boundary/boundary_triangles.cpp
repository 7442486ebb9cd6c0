#include "sim/boundary/boundary_triangles.h"

#include <array>
#include <unordered_map>
#include <utility>

#include "sim/boundary/boundary_set.h"
#include "sim/boundary/surface.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_boundary.h"

namespace orilla {

namespace {

// Four corners counter-clockwise seen from the side `normal` points to, as two triangles.
void quad(BoundaryTriangles& t, const Vec3 (&c)[4], Vec3 normal) {
    const uint32_t base = static_cast<uint32_t>(t.positions.size());
    for (const Vec3& p : c) {
        t.positions.push_back(p);
        t.normals.push_back(normal);
        t.colors.push_back(Vec4{});
    }
    for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) t.indices.push_back(base + k);
}

// The face of the box [lo, hi] normal to `axis` on side `sign`, wound outwards.
void boxFace(BoundaryTriangles& t, Vec3 lo, Vec3 hi, int axis, float sign) {
    // u x v = e_axis; for the minus face v x u, so that the corners turn about the outward normal.
    int u = (axis + 1) % 3, v = (axis + 2) % 3;
    if (sign < 0) std::swap(u, v);
    const float plane = sign > 0 ? component(hi, axis) : component(lo, axis);
    Vec3 c[4];
    const float us[4] = {component(lo, u), component(hi, u), component(hi, u), component(lo, u)};
    const float vs[4] = {component(lo, v), component(lo, v), component(hi, v), component(hi, v)};
    for (int k = 0; k < 4; ++k) {
        componentRef(c[k], axis) = plane;
        componentRef(c[k], u) = us[k];
        componentRef(c[k], v) = vs[k];
    }
    Vec3 normal;
    componentRef(normal, axis) = sign;
    quad(t, c, normal);
}

// A rectangle [x0, x1] x [z0, z1] in the plane y = 0, facing -y (a 2-D scene is seen along +y).
void planeRect(BoundaryTriangles& t, float x0, float x1, float z0, float z1) {
    const Vec3 c[4] = {{x0, 0.f, z0}, {x1, 0.f, z0}, {x1, 0.f, z1}, {x0, 0.f, z1}};
    quad(t, c, Vec3{0.f, -1.f, 0.f});
}

BoundaryTriangles boxTriangles(const SceneDesc& scene, const BoundaryDesc& d) {
    BoundaryTriangles t;
    t.fluidInside = d.orientation == Orientation::Inside;
    const unsigned faces = t.fluidInside ? faceMask(d.faces) : 63u;
    const Vec3 lo = d.box.min, hi = d.box.max;
    if (scene.dimension == 2) {
        // Seen along y, a wall face is a line: draw the solid behind it as a band in the plane.
        t.twoSided = true;
        if (!t.fluidInside) {
            planeRect(t, lo.x, hi.x, lo.z, hi.z);
            return t;
        }
        const float w = scene.fluid.spacing;
        if (faces & kFaceMinusX) planeRect(t, lo.x - w, lo.x, lo.z - w, hi.z + w);
        if (faces & kFacePlusX) planeRect(t, hi.x, hi.x + w, lo.z - w, hi.z + w);
        if (faces & kFaceMinusZ) planeRect(t, lo.x - w, hi.x + w, lo.z - w, lo.z);
        if (faces & kFacePlusZ) planeRect(t, lo.x - w, hi.x + w, hi.z, hi.z + w);
        return t;
    }
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side)
            if (faces & (1u << (2 * axis + side))) boxFace(t, lo, hi, axis, side ? 1.f : -1.f);
    return t;
}

// Shared where position, normal and colour agree (a smooth mesh shares its vertices; a flat one
// splits them at every crease).
BoundaryTriangles meshTriangles(const BoundaryDesc& d) {
    mesh::TriMesh m = mesh::importMesh(d.mesh, /*attributes=*/true);
    mesh::transformMesh(m, mesh::Transform(d.transform));
    // The same analysis as the simulation's (loadMesh): the same triangles, oriented outwards;
    // its warnings were printed when the scene was loaded.
    const mesh::MeshReport report = mesh::analyzeMesh(m, d.mesh);
    BoundaryTriangles t;
    t.fluidInside = d.orientation == Orientation::Inside;
    t.twoSided = mesh::isTwoSided(d, report);
    // Keyed by the vertex's bytes (position, normal, colour): a hash map, as a mesh may have
    // millions of corners.
    using Key = std::array<float, 10>;
    struct KeyHash {
        size_t operator()(const Key& k) const { return size_t(mesh::fnv1a(k.data(), sizeof(Key))); }
    };
    std::unordered_map<Key, uint32_t, KeyHash> shared;
    shared.reserve(3 * m.triangles.size());
    for (size_t i = 0; i < m.triangles.size(); ++i) {
        const auto& tri = m.triangles[i];
        const Vec3 a = m.vertices[tri[0]], b = m.vertices[tri[1]], c = m.vertices[tri[2]];
        const Vec3 face = unitOrZero(cross(b - a, c - a));
        Vec3 n[3] = {face, face, face};
        if (!m.cornerNormals.empty()) {
            const auto& cn = m.cornerNormals[i];
            // The file's normals, on the side the (re-oriented) triangle faces.
            const float side = dot(cn[0] + cn[1] + cn[2], face) < 0.f ? -1.f : 1.f;
            for (int k = 0; k < 3; ++k)
                if (length2(cn[k]) > 0.f) n[k] = unitOrZero(cn[k]) * side;
        }
        const Vec4 color = m.colors.empty() ? Vec4{} : m.colors[i];
        for (int k = 0; k < 3; ++k) {
            const Vec3 p = m.vertices[tri[k]];
            const Key key{p.x, p.y, p.z, n[k].x, n[k].y, n[k].z, color.x, color.y, color.z, color.w};
            auto [it, fresh] = shared.try_emplace(key, static_cast<uint32_t>(t.positions.size()));
            if (fresh) {
                t.positions.push_back(p);
                t.normals.push_back(n[k]);
                t.colors.push_back(color);
            }
            t.indices.push_back(it->second);
        }
    }
    return t;
}

}  // namespace

BoundaryTriangles boundaryTriangles(const SceneDesc& scene, int b) {
    const BoundaryDesc& d = scene.boundaries.at(static_cast<size_t>(b));
    return d.type == BoundaryShape::Mesh ? meshTriangles(d) : boxTriangles(scene, d);
}

}  // namespace orilla
