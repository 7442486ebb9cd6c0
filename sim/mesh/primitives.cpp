#include "sim/mesh/primitives.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>

#include "sim/core/error.h"

namespace orilla::mesh {

namespace {
constexpr float kPi = 3.14159265358979f;

void quad(TriMesh& m, int a, int b, int c, int d) {  // counter-clockwise a b c d
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({a, c, d});
}
}  // namespace

TriMesh makeBox(Vec3 lo, Vec3 hi) {
    TriMesh m;
    for (int i = 0; i < 8; ++i)
        m.vertices.push_back(Vec3{i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
    quad(m, 0, 2, 3, 1);  // -z
    quad(m, 4, 5, 7, 6);  // +z
    quad(m, 0, 1, 5, 4);  // -y
    quad(m, 2, 6, 7, 3);  // +y
    quad(m, 0, 4, 6, 2);  // -x
    quad(m, 1, 3, 7, 5);  // +x
    return m;
}

TriMesh makeSphere(float r, int subdivisions) {
    TriMesh m;
    const float t = (1.f + std::sqrt(5.f)) / 2.f;
    const float v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                            {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (const auto& p : v) m.vertices.push_back(Vec3{p[0], p[1], p[2]});
    m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (int s = 0; s < subdivisions; ++s) {
        std::map<std::pair<int, int>, int> mid;
        auto midpoint = [&](int a, int b) {
            const auto key = std::make_pair(std::min(a, b), std::max(a, b));
            if (auto it = mid.find(key); it != mid.end()) return it->second;
            m.vertices.push_back((m.vertices[a] + m.vertices[b]) * 0.5f);
            return mid[key] = static_cast<int>(m.vertices.size() - 1);
        };
        std::vector<std::array<int, 3>> next;
        for (const auto& tri : m.triangles) {
            const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
            next.push_back({tri[0], a, c});
            next.push_back({tri[1], b, a});
            next.push_back({tri[2], c, b});
            next.push_back({a, b, c});
        }
        m.triangles.swap(next);
    }
    for (Vec3& p : m.vertices) p = p * (r / length(p));
    return m;
}

TriMesh makeCylinder(float r, float h, int n) {
    TriMesh m;
    for (int i = 0; i < n; ++i) {
        const float a = 2 * kPi * i / n;
        m.vertices.push_back(Vec3{r * std::cos(a), r * std::sin(a), 0});
        m.vertices.push_back(Vec3{r * std::cos(a), r * std::sin(a), h});
    }
    const int cb = 2 * n, ct = 2 * n + 1;
    m.vertices.push_back(Vec3{0, 0, 0});
    m.vertices.push_back(Vec3{0, 0, h});
    for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        quad(m, 2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
        m.triangles.push_back({cb, 2 * j, 2 * i});
        m.triangles.push_back({ct, 2 * i + 1, 2 * j + 1});
    }
    return m;
}

TriMesh makeTorus(float R, float r, int n, int k) {
    TriMesh m;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < k; ++j) {
            const float u = 2 * kPi * i / n, v = 2 * kPi * j / k;
            m.vertices.push_back(Vec3{(R + r * std::cos(v)) * std::cos(u),
                                      (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
        }
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < k; ++j) {
            const int i1 = (i + 1) % n, j1 = (j + 1) % k;
            quad(m, i * k + j, i1 * k + j, i1 * k + j1, i * k + j1);
        }
    return m;
}

TriMesh makeFunnel(float top, float bottom, float h, int n) {
    TriMesh m;
    for (int i = 0; i < n; ++i) {
        const float a = 2 * kPi * i / n;
        m.vertices.push_back(Vec3{bottom * std::cos(a), bottom * std::sin(a), 0});
        m.vertices.push_back(Vec3{top * std::cos(a), top * std::sin(a), h});
    }
    for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        quad(m, 2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
    }
    return m;
}

TriMesh makeRamp(float L, float W, float H) {
    TriMesh m;
    m.vertices = {{0, 0, 0}, {L, 0, 0}, {L, W, 0}, {0, W, 0}, {L, 0, H}, {L, W, H}};
    quad(m, 0, 3, 2, 1);  // bottom (-z)
    quad(m, 1, 2, 5, 4);  // back (+x)
    quad(m, 0, 4, 5, 3);  // slope
    m.triangles.push_back({0, 1, 4});  // -y
    m.triangles.push_back({3, 5, 2});  // +y
    return m;
}

TriMesh makeSheet(float size, int n) {
    TriMesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            m.vertices.push_back(Vec3{size * i / n - size / 2, size * j / n - size / 2, 0});
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i;
            quad(m, a, a + 1, a + n + 2, a + n + 1);
        }
    return m;
}

void writeObj(const TriMesh& m, const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw Error(path + ": cannot write");
    std::fprintf(f, "# orilla procedural mesh\n");
    for (const Vec3& v : m.vertices) std::fprintf(f, "v %.7g %.7g %.7g\n", v.x, v.y, v.z);
    for (const auto& t : m.triangles) std::fprintf(f, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    if (std::fclose(f)) throw Error(path + ": cannot write");
}

void writeStl(const TriMesh& m, const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    char header[80] = "orilla procedural mesh (binary STL)";
    out.write(header, 80);
    const uint32_t n = static_cast<uint32_t>(m.triangles.size());
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : m.triangles) {
        const Vec3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
        Vec3 nrm = cross(b - a, c - a);
        const float l = length(nrm);
        if (l > 0) nrm = nrm / l;
        const float rec[12] = {nrm.x, nrm.y, nrm.z, a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z};
        out.write(reinterpret_cast<const char*>(rec), sizeof(rec));
        const uint16_t attr = 0;
        out.write(reinterpret_cast<const char*>(&attr), 2);
    }
    if (!out) throw Error(path + ": cannot write");
}

void writePlyPoints(const std::vector<Vec3>& pts, const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw Error(path + ": cannot write");
    std::fprintf(f, "ply\nformat ascii 1.0\nelement vertex %zu\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n", pts.size());
    for (const Vec3& p : pts) std::fprintf(f, "%.7g %.7g %.7g\n", p.x, p.y, p.z);
    if (std::fclose(f)) throw Error(path + ": cannot write");
}

}  // namespace orilla::mesh
