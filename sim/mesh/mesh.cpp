#include "sim/mesh/mesh.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <unordered_map>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "sim/core/error.h"

namespace orilla::mesh {

namespace fs = std::filesystem;

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

// R = Rz Ry Rx (extrinsic x, then y, then z), angles in degrees.
Vec3 Transform::apply(Vec3 p) const {
    const float k = 3.14159265358979f / 180.f;
    p = Vec3{p.x * scale.x, p.y * scale.y, p.z * scale.z};
    const float cx = std::cos(rotation.x * k), sx = std::sin(rotation.x * k);
    const float cy = std::cos(rotation.y * k), sy = std::sin(rotation.y * k);
    const float cz = std::cos(rotation.z * k), sz = std::sin(rotation.z * k);
    p = Vec3{p.x, cx * p.y - sx * p.z, sx * p.y + cx * p.z};
    p = Vec3{cy * p.x + sy * p.z, p.y, -sy * p.x + cy * p.z};
    p = Vec3{cz * p.x - sz * p.y, sz * p.x + cz * p.y, p.z};
    return p + translation;
}

Vec3 Transform::applyToNormal(Vec3 n) const {
    Transform rotation = *this;
    rotation.scale = Vec3{1.f, 1.f, 1.f};
    rotation.translation = Vec3{};
    const Vec3 s{scale.x != 0 ? n.x / scale.x : n.x, scale.y != 0 ? n.y / scale.y : n.y,
                 scale.z != 0 ? n.z / scale.z : n.z};
    const Vec3 r = rotation.apply(s);
    const float len = length(r);
    return len > 0 ? r / len : Vec3{};
}

bool Transform::isIdentity() const {
    return scale.x == 1 && scale.y == 1 && scale.z == 1 && rotation.x == 0 && rotation.y == 0 &&
           rotation.z == 0 && translation.x == 0 && translation.y == 0 && translation.z == 0;
}

// The material's diffuse colour, w = 1; none (w = 0) for assimp's stand-in material of a file
// without materials.
Vec4 materialColor(const aiScene* scene, const aiMesh* am) {
    if (am->mMaterialIndex >= scene->mNumMaterials) return Vec4{};
    const aiMaterial* material = scene->mMaterials[am->mMaterialIndex];
    aiString name;
    if (material->Get(AI_MATKEY_NAME, name) == AI_SUCCESS &&
        std::string(name.C_Str()) == AI_DEFAULT_MATERIAL_NAME)
        return Vec4{};
    aiColor3D c;
    if (material->Get(AI_MATKEY_COLOR_DIFFUSE, c) != AI_SUCCESS) return Vec4{};
    if (!std::isfinite(c.r) || !std::isfinite(c.g) || !std::isfinite(c.b)) return Vec4{};
    return Vec4{c.r, c.g, c.b, 1.f};
}

TriMesh importMesh(const std::string& path, bool attributes) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path + ": mesh file not found");
    Assimp::Importer importer;
    // Points and lines are dropped; vertices are welded below by position only (assimp's
    // JoinIdenticalVertices also compares normals and texture coordinates, which leaves a box
    // with split corners looking open).
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const aiScene* scene = importer.ReadFile(
        path, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_PreTransformVertices);
    if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode) {
        std::string why = importer.GetErrorString();
        throw Error(path + ": cannot read the mesh" + (why.empty() ? "" : ": " + why));
    }
    TriMesh m;
    std::unordered_map<uint64_t, std::vector<int>> weld;  // hash of the position bits -> vertices
    auto vertexId = [&](const aiVector3D& v) {
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
            throw Error(path + ": the mesh has a vertex with a non-finite coordinate");
        const Vec3 p{v.x, v.y, v.z};
        auto& bucket = weld[fnv1a(&p, sizeof(p))];
        for (int id : bucket) {
            const Vec3& q = m.vertices[id];
            if (q.x == p.x && q.y == p.y && q.z == p.z) return id;
        }
        m.vertices.push_back(p);
        bucket.push_back(static_cast<int>(m.vertices.size() - 1));
        return bucket.back();
    };
    for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
        const aiMesh* am = scene->mMeshes[i];
        if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        const Vec4 color = attributes ? materialColor(scene, am) : Vec4{};
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace& face = am->mFaces[f];
            if (face.mNumIndices != 3) continue;
            std::array<int, 3> t{};
            for (int k = 0; k < 3; ++k) {
                if (face.mIndices[k] >= am->mNumVertices)
                    throw Error(path + ": a triangle indexes a vertex that does not exist");
                t[k] = vertexId(am->mVertices[face.mIndices[k]]);
            }
            m.triangles.push_back(t);
            if (attributes) {
                std::array<Vec3, 3> n{};
                if (am->HasNormals())
                    for (int k = 0; k < 3; ++k) {
                        const aiVector3D& v = am->mNormals[face.mIndices[k]];
                        if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z))
                            n[k] = Vec3{v.x, v.y, v.z};
                    }
                m.cornerNormals.push_back(n);
                m.colors.push_back(color);
            }
        }
    }
    if (m.triangles.empty())
        throw Error(path + ": the file holds no triangles (points, lines or an empty scene)");
    return m;
}

void transformMesh(TriMesh& m, const Transform& t) {
    if (t.isIdentity()) return;
    for (Vec3& v : m.vertices) v = t.apply(v);
    for (auto& corners : m.cornerNormals)
        for (Vec3& n : corners) n = t.applyToNormal(n);
    if (t.scale.x * t.scale.y * t.scale.z < 0) {  // a mirror turns the winding inside out
        for (auto& tri : m.triangles) std::swap(tri[1], tri[2]);
        for (auto& corners : m.cornerNormals) std::swap(corners[1], corners[2]);
    }
}

namespace {
struct EdgeUse {
    uint64_t key;  // (min vertex << 32) | max vertex
    int tri;
    int forward;   // 1: the triangle walks min -> max
    bool operator<(const EdgeUse& o) const { return key != o.key ? key < o.key : tri < o.tri; }
};

double signedVolume(const TriMesh& m, const std::vector<int>& tris) {
    double v = 0;  // divergence theorem: sum of a . (b x c) / 6
    for (int t : tris) {
        const Vec3 a = m.vertices[m.triangles[t][0]], b = m.vertices[m.triangles[t][1]],
                   c = m.vertices[m.triangles[t][2]];
        v += (double(a.x) * (double(b.y) * c.z - double(b.z) * c.y) -
              double(a.y) * (double(b.x) * c.z - double(b.z) * c.x) +
              double(a.z) * (double(b.x) * c.y - double(b.y) * c.x)) / 6.0;
    }
    return v;
}
}  // namespace

MeshReport analyzeMesh(TriMesh& m, const std::string& file) {
    MeshReport r;
    r.file = file;
    r.inputTriangles = m.triangles.size();
    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (const Vec3& v : m.vertices) lo = vmin(lo, v), hi = vmax(hi, v);
    const double diag = length(hi - lo);
    // Degenerate: repeated vertices or an area below 1e-12 of the bounding box's diagonal squared.
    std::vector<std::array<int, 3>> kept;
    std::vector<std::array<Vec3, 3>> keptNormals;
    std::vector<Vec4> keptColors;
    kept.reserve(m.triangles.size());
    for (size_t i = 0; i < m.triangles.size(); ++i) {
        const auto& t = m.triangles[i];
        const Vec3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
        const double area2 = length(cross(b - a, c - a));
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area2 > 1e-12 * diag * diag)) {
            ++r.degenerate;
            continue;
        }
        kept.push_back(t);
        if (i < m.cornerNormals.size()) keptNormals.push_back(m.cornerNormals[i]);
        if (i < m.colors.size()) keptColors.push_back(m.colors[i]);
    }
    m.triangles.swap(kept);
    m.cornerNormals.swap(keptNormals);
    m.colors.swap(keptColors);
    // Turns triangle t over (its corner normals go with their corners).
    auto flip = [&m](int t) {
        std::swap(m.triangles[t][1], m.triangles[t][2]);
        if (size_t(t) < m.cornerNormals.size()) std::swap(m.cornerNormals[t][1], m.cornerNormals[t][2]);
    };
    if (m.triangles.empty())
        throw Error(file + ": every triangle of the mesh is degenerate (zero area)");
    if (r.degenerate)
        r.warnings.push_back(std::to_string(r.degenerate) + " degenerate triangles removed");

    const int nt = static_cast<int>(m.triangles.size());
    std::vector<EdgeUse> uses;
    uses.reserve(3 * size_t(nt));
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
            uses.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), t, a < b});
        }
    std::sort(uses.begin(), uses.end());
    // Manifold neighbours per triangle edge (-1: none or non-manifold).
    std::vector<std::array<int, 3>> nbr(nt, {-1, -1, -1});
    auto edgeSlot = [&](int t, uint64_t key) {
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
            if (((uint64_t(std::min(a, b)) << 32) | std::max(a, b)) == key) return k;
        }
        return 0;
    };
    for (size_t i = 0; i < uses.size();) {
        size_t j = i;
        while (j < uses.size() && uses[j].key == uses[i].key) ++j;
        if (j - i == 1) ++r.boundaryEdges;
        else if (j - i > 2) ++r.nonManifoldEdges;
        else {
            nbr[uses[i].tri][edgeSlot(uses[i].tri, uses[i].key)] = uses[i + 1].tri;
            nbr[uses[i + 1].tri][edgeSlot(uses[i + 1].tri, uses[i].key)] = uses[i].tri;
        }
        i = j;
    }
    // Consistent orientation: a breadth-first walk from the lowest unvisited triangle; a
    // neighbour that walks the shared edge in the same direction is flipped. A conflict with an
    // already placed triangle means the surface is not orientable (or self-overlapping).
    std::vector<int> comp(nt, -1);
    std::vector<std::vector<int>> comps;
    size_t conflicts = 0;
    auto walks = [&](int t, int a, int b) {
        for (int k = 0; k < 3; ++k)
            if (m.triangles[t][k] == a && m.triangles[t][(k + 1) % 3] == b) return true;
        return false;
    };
    for (int seed = 0; seed < nt; ++seed) {
        if (comp[seed] >= 0) continue;
        const int c = static_cast<int>(comps.size());
        comps.emplace_back();
        std::vector<int> queue{seed};
        comp[seed] = c;
        for (size_t q = 0; q < queue.size(); ++q) {
            const int t = queue[q];
            comps[c].push_back(t);
            for (int k = 0; k < 3; ++k) {
                const int u = nbr[t][k];
                if (u < 0) continue;
                const int a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
                const bool same = walks(u, a, b);
                if (comp[u] < 0) {
                    if (same) {
                        flip(u);
                        ++r.flippedTriangles;
                    }
                    comp[u] = c;
                    queue.push_back(u);
                } else if (same) {
                    ++conflicts;
                }
            }
        }
    }
    // Outwards: a closed component with a negative volume is inside out.
    bool allClosed = true;
    for (const auto& tris : comps) {
        bool closed = true;
        for (int t : tris)
            for (int k = 0; k < 3; ++k) closed = closed && nbr[t][k] >= 0;
        allClosed = allClosed && closed;
        double v = signedVolume(m, tris);
        if (closed && v < 0) {
            for (int t : tris) flip(t);
            r.invertedNormals = true;
            v = -v;
        }
        r.volume += v;
    }
    r.watertight = allClosed && r.boundaryEdges == 0 && r.nonManifoldEdges == 0 && conflicts == 0;
    for (const auto& t : m.triangles)
        r.area += 0.5 * length(cross(m.vertices[t[1]] - m.vertices[t[0]],
                                     m.vertices[t[2]] - m.vertices[t[0]]));
    r.min = lo;
    r.max = hi;
    if (r.boundaryEdges)
        r.warnings.push_back("not watertight: " + std::to_string(r.boundaryEdges) +
                             " open edges (sampled as a two-sided sheet unless sides is 'one')");
    if (r.nonManifoldEdges)
        r.warnings.push_back(std::to_string(r.nonManifoldEdges) +
                             " non-manifold edges (shared by three or more triangles)");
    if (conflicts)
        r.warnings.push_back("the triangles cannot be oriented consistently (" +
                             std::to_string(conflicts) + " conflicting edges): inside/outside "
                             "near them is unreliable");
    if (r.flippedTriangles)
        r.warnings.push_back(std::to_string(r.flippedTriangles) +
                             " triangles had inconsistent winding: re-oriented");
    if (r.invertedNormals) r.warnings.push_back("the normals pointed inwards: flipped");
    if (diag < 1e-3 || diag > 1e4) {
        std::ostringstream s;
        s << "bounding-box diagonal " << diag << " m: wrong units? (use transform.scale)";
        r.warnings.push_back(s.str());
    }
    return r;
}

std::shared_ptr<const LoadedMesh> loadMesh(const std::string& path, const Transform& t) {
    static std::mutex mutex;
    static std::map<std::string, std::shared_ptr<const LoadedMesh>> cache;
    std::error_code ec;
    const std::string abs = fs::absolute(path, ec).lexically_normal().string();
    std::ostringstream key;
    key << abs << '|' << fs::file_size(abs, ec) << '|'
        << fs::last_write_time(abs, ec).time_since_epoch().count();
    for (float v : {t.scale.x, t.scale.y, t.scale.z, t.rotation.x, t.rotation.y, t.rotation.z,
                    t.translation.x, t.translation.y, t.translation.z})
        key << '|' << v;
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = cache.find(key.str()); it != cache.end()) return it->second;
    auto out = std::make_shared<LoadedMesh>();
    out->mesh = importMesh(path);
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    const std::string b = bytes.str();
    out->contentHash = fnv1a(b.data(), b.size());
    transformMesh(out->mesh, t);
    out->transform = t;
    out->report = analyzeMesh(out->mesh, path);
    for (const auto& w : out->report.warnings)
        std::fprintf(stderr, "%s: warning: %s\n", path.c_str(), w.c_str());
    cache[key.str()] = out;
    return out;
}

}  // namespace orilla::mesh
