// Mesh boundaries: import of every assimp format in the test models and clean
// rejection of the malformed ones, the signed distance against a brute-force reference, the
// sampler's coverage on the boundary arrays a scene loads, sample counts, surface ids, the fill
// volume, the cache and the scene keys.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "sim/core/error.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_boundary.h"
#include "sim/mesh/mesh_cache.h"
#include "sim/mesh/mesh_distance.h"
#include "sim/mesh/mesh_sampler.h"
#include "sim/mesh/primitives.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;
using namespace orilla::mesh;
namespace fs = std::filesystem;

namespace {

std::string models() { return ORILLA_ASSIMP_MODELS; }

#define REQUIRE_MODELS()                                                                 \
    if (!fs::is_directory(models())) GTEST_SKIP() << "assimp-testmodels not installed at " \
                                                  << models()

// Generalized winding number of a closed mesh at p: the solid angles of its triangles over 4 pi
// [Jacobson et al. 2013; solid angle of a triangle: Van Oosterom & Strackee 1983]. An inside
// test independent of the pseudo-normals under test.
double winding(const TriMesh& m, Vec3 p) {
    double w = 0;
    for (const auto& t : m.triangles) {
        const Vec3 a = m.vertices[t[0]] - p, b = m.vertices[t[1]] - p, c = m.vertices[t[2]] - p;
        const double la = length(a), lb = length(b), lc = length(c);
        const double num = dot(a, cross(b, c));
        const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
        w += 2 * std::atan2(num, den);
    }
    return w / (4 * M_PI);
}

double bruteDistance(const TriMesh& m, Vec3 p) {
    double best = 1e30;
    for (const auto& t : m.triangles) {
        int f;
        const Vec3 q = closestOnTriangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], f);
        best = std::min(best, double(length(p - q)));
    }
    return best;
}

std::string writeScene(const std::string& dir, const std::string& boundaries,
                       const std::string& blocks, float spacing = 0.02f,
                       const std::string& extra = "") {
    const std::string path = dir + "/scene.json";
    std::ofstream(path) << R"({"version": 1, "name": "mesh_test", "dimension": 3,
        "fluid": {"spacing": )" << spacing << R"(}, )" << extra << R"(
        "fluid_blocks": [)" << blocks << R"(], "boundaries": [)" << boundaries << "]}";
    return path;
}

// The samples of boundary `b` in the arrays a Simulation actually holds.
std::vector<Vec3> loadedSamples(const Simulation& sim, int b) {
    const BoundaryView v = sim.boundaryView();
    std::vector<Vec3> out;
    for (int i = 0; i < v.n; ++i)
        if (v.boundaryId[i] == b) out.push_back(xyz(v.x[i]));
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Import

TEST(MeshImport, EveryFormatOfTheTestModels) {
    REQUIRE_MODELS();
    for (const char* f : {"OBJ/box.obj", "STL/Spider_ascii.stl", "STL/Spider_binary.stl",
                          "PLY/cube.ply", "PLY/cube_binary.ply", "glTF2/BoxTextured-glTF/BoxTextured.gltf",
                          "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", "FBX/box.fbx",
                          "Collada/duck.dae", "OFF/Cube.off", "3DS/fels.3ds"}) {
        const std::string path = models() + "/" + f;
        if (!fs::exists(path)) {
            ADD_FAILURE() << "test model missing: " << path;
            continue;
        }
        TriMesh m = importMesh(path);
        EXPECT_GT(m.triangles.size(), 0u) << f;
        const MeshReport r = analyzeMesh(m, path);
        EXPECT_GT(r.area, 0) << f;
    }
    // assimp's box.obj: closed, outward, its volume that of its bounding box.
    TriMesh box = importMesh(models() + "/OBJ/box.obj");
    const MeshReport r = analyzeMesh(box, "box.obj");
    EXPECT_TRUE(r.watertight);
    const Vec3 e = r.max - r.min;
    EXPECT_NEAR(r.volume, double(e.x) * e.y * e.z, 1e-4);
}

TEST(MeshImport, MalformedFilesAreRejectedWithTheirName) {
    REQUIRE_MODELS();
    const std::string dir = test::tempDir("mesh_malformed");
    std::ofstream(dir + "/garbage.stl") << "solid x\nfacet normal oops\n\x01\x02 not an stl";
    {
        std::ofstream f(dir + "/truncated.stl", std::ios::binary);
        char header[80] = {};
        f.write(header, 80);
        const uint32_t n = 1000;  // announces 1000 triangles, holds none
        f.write(reinterpret_cast<const char*>(&n), 4);
    }
    std::ofstream(dir + "/empty.obj") << "";
    for (const std::string& path :
         {dir + "/missing.obj", dir + "/garbage.stl", dir + "/truncated.stl", dir + "/empty.obj",
          models() + "/OBJ/point_cloud.obj", models() + "/OBJ/testline.obj",
          models() + "/glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", models() + "/OFF/invalid.off",
          models() + "/glTF2/MissingBin/BoxTextured.gltf",
          models() + "/glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb"}) {
        if (path.rfind(models(), 0) == 0 && !fs::exists(path)) {
            ADD_FAILURE() << "test model missing: " << path;
            continue;
        }
        try {
            TriMesh m = importMesh(path);
            analyzeMesh(m, path);
            ADD_FAILURE() << path << ": accepted (" << m.triangles.size() << " triangles)";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
}

TEST(MeshImport, DegenerateNonManifoldAndInvertedAreReported) {
    const std::string dir = test::tempDir("mesh_bad");
    // A box turned inside out, plus a zero-area triangle and a fin sharing one edge (non-manifold).
    TriMesh m = makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1});
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    m.triangles.push_back({0, 1, 1});
    m.vertices.push_back(Vec3{0.5f, -1, 0});
    m.triangles.push_back({0, 1, 8});
    writeObj(m, dir + "/bad.obj");
    TriMesh in = importMesh(dir + "/bad.obj");
    const MeshReport r = analyzeMesh(in, dir + "/bad.obj");
    EXPECT_GE(r.degenerate, 1u);
    EXPECT_EQ(r.nonManifoldEdges, 1u);
    EXPECT_FALSE(r.watertight);
    EXPECT_GE(r.warnings.size(), 2u);
    // The same box without the fin: closed, its normals flipped back outwards.
    TriMesh inverted = makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1});
    for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
    const MeshReport r2 = analyzeMesh(inverted, "inverted");
    EXPECT_TRUE(r2.invertedNormals);
    EXPECT_TRUE(r2.watertight);
    EXPECT_NEAR(r2.volume, 1.0, 1e-6);
    // Inconsistent winding: one face pair flipped is re-oriented.
    TriMesh mixed = makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1});
    std::swap(mixed.triangles[3][1], mixed.triangles[3][2]);
    const MeshReport r3 = analyzeMesh(mixed, "mixed");
    EXPECT_EQ(r3.flippedTriangles, 1u);
    EXPECT_TRUE(r3.watertight);
    EXPECT_NEAR(r3.volume, 1.0, 1e-6);
}

TEST(MeshImport, TransformScaleRotateTranslate) {
    TriMesh m = makeBox(Vec3{0, 0, 0}, Vec3{1, 2, 3});
    Transform t;
    t.scale = Vec3{2, 1, 1};
    t.rotation = Vec3{0, 0, 90};
    t.translation = Vec3{10, 0, 0};
    transformMesh(m, t);
    const MeshReport r = analyzeMesh(m, "t");
    // x in [0, 2], y in [0, 2] -> rotated 90 about z: x' = -y, y' = x; then +10 in x.
    EXPECT_NEAR(r.min.x, 8, 1e-5);
    EXPECT_NEAR(r.max.x, 10, 1e-5);
    EXPECT_NEAR(r.min.y, 0, 1e-5);
    EXPECT_NEAR(r.max.y, 2, 1e-5);
    EXPECT_NEAR(r.volume, 12, 1e-4);
    EXPECT_FALSE(r.invertedNormals);
    // A mirror keeps the normals outwards.
    TriMesh mirrored = makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1});
    Transform mt;
    mt.scale = Vec3{-1, 1, 1};
    transformMesh(mirrored, mt);
    EXPECT_FALSE(analyzeMesh(mirrored, "m").invertedNormals);
}

// ---------------------------------------------------------------------------------------------
// Signed distance

TEST(MeshDistance, MatchesBruteForceAndWindingNumber) {
    for (int shape = 0; shape < 3; ++shape) {
        TriMesh m = shape == 0 ? makeSphere(0.5f, 3)
                               : shape == 1 ? makeBox(Vec3{0, 0, 0}, Vec3{1, 0.5f, 0.3f})
                                            : makeTorus(0.35f, 0.15f, 32, 16);
        analyzeMesh(m, "shape");
        DistanceOptions o;
        o.exactBand = 0.15f;
        const DistanceData d = buildDistance(m, o);
        const MeshField f = d.field();
        // The exact search runs where the coarse value is below exactBand: certainly where the
        // true distance is below exactBand - c sqrt 3.
        const double exactFor = f.exactBand - 1.7321 * 1.001 * f.cell;
        std::mt19937 rng(7 + shape);
        std::uniform_real_distribution<float> u(-0.8f, 1.2f);
        int near = 0;
        for (int k = 0; k < 3000; ++k) {
            const Vec3 p{u(rng), u(rng), u(rng)};
            const bool inside = winding(m, p) > 0.5;
            const double ref = bruteDistance(m, p) * (inside ? -1 : 1);
            const float phi = f.signedDistance(p);
            ASSERT_EQ(phi < 0, inside) << "shape " << shape << " at " << p.x << " " << p.y << " " << p.z
                                       << ": phi " << phi << ", reference " << ref;
            // Exact near the surface; farther, within c sqrt 3 of phi clamped to +-B inside the
            // grid, and at least that far beyond it.
            const double B = f.exactBand + 2 * f.cell, clamped = std::clamp(ref, -B, B);
            const Vec3 hi = f.origin + Vec3{f.cell * (f.nx - 1), f.cell * (f.ny - 1), f.cell * (f.nz - 1)};
            const bool inGrid = vmin(vmax(p, f.origin), hi).x == p.x && vmin(vmax(p, f.origin), hi).y == p.y &&
                                vmin(vmax(p, f.origin), hi).z == p.z;
            if (std::abs(ref) < exactFor) {
                ++near;
                EXPECT_NEAR(phi, ref, 1e-5) << shape;
            } else if (inGrid) {
                EXPECT_NEAR(phi, clamped, 1.7321 * f.cell) << shape;
            } else {
                EXPECT_GE(std::abs(phi), std::abs(clamped) - 1.7321 * f.cell) << shape;
            }
        }
        EXPECT_GT(near, 100);
        // Container orientation flips the sign.
        o.obstacle = false;
        const DistanceData c = buildDistance(m, o);
        for (const Vec3 p : {Vec3{0.1f, 0.2f, 0.15f}, Vec3{0.5f, 0.5f, 0.5f}, Vec3{-0.3f, 0.f, 0.1f}})
            EXPECT_NEAR(c.field().signedDistance(p), -f.signedDistance(p), 1e-6f) << shape;
    }
}

TEST(MeshDistance, OpenSheetIsUnsigned) {
    TriMesh m = makeSheet(1.f, 4);
    analyzeMesh(m, "sheet");
    DistanceOptions o;
    o.twoSided = true;
    o.exactBand = 0.1f;
    const DistanceData d = buildDistance(m, o);  // owns the arrays the field points into
    const MeshField f = d.field();
    EXPECT_NEAR(f.signedDistance(Vec3{0.1f, 0.1f, 0.05f}), 0.05f, 1e-6f);
    EXPECT_NEAR(f.signedDistance(Vec3{0.1f, 0.1f, -0.05f}), 0.05f, 1e-6f);
    EXPECT_GT(f.signedDistance(Vec3{0.f, 0.f, -0.7f}), 0.f);
}

// ---------------------------------------------------------------------------------------------
// Sampling, checked on the arrays a scene loads

struct CoverageCase {
    const char* name;
    TriMesh mesh;
    std::string file;  // a test model instead of `mesh`
    const char* transform;
};

TEST(MeshSampling, CoverageOnLoadedBoundaries) {
    const std::string dir = test::tempDir("mesh_coverage");
    setCacheEnabled(false);
    std::vector<CoverageCase> cases = {
        {"sphere", makeSphere(0.15f, 3), "", "{}"},
        {"cube", makeBox(Vec3{0, 0, 0}, Vec3{0.2f, 0.2f, 0.2f}), "",
         R"({"rotation": [20, 35, 10]})"},  // sharp corners, not aligned with anything
        {"thin_plate", makeBox(Vec3{0, 0, 0}, Vec3{0.3f, 0.2f, 0.008f}), "", "{}"},  // thinner than a spacing
        {"open_sheet", makeSheet(0.3f, 3), "", R"({"rotation": [30, 0, 0]})"},
    };
    if (fs::is_directory(models()))
        cases.push_back({"wuson", {}, models() + "/STL/Wuson.stl", R"({"scale": [0.1, 0.1, 0.1]})"});
    const float spacing = 0.02f, rf = spacing / 2, bspacing = 1.9f * rf;
    for (auto& c : cases) {
        std::string file = c.file;
        if (file.empty()) writeObj(c.mesh, file = dir + "/" + c.name + ".obj");
        const std::string boundaries =
            R"({"name": "tank", "type": "box", "min": [-0.6, -0.6, -0.6], "max": [0.6, 0.6, 0.6]},
               {"name": "obstacle", "type": "mesh", "orientation": "outside", "mesh": ")" + file +
            R"(", "transform": )" + c.transform + "}";
        const SceneDesc scene = loadScene(
            writeScene(dir, boundaries, R"({"min": [-0.55, -0.55, -0.55], "max": [-0.45, -0.45, -0.45]})"));
        Simulation sim(scene, Backend::Cpu);
        const std::vector<Vec3> s = loadedSamples(sim, 1);
        ASSERT_GT(s.size(), 0u) << c.name;
        auto m = loadMesh(scene.boundaries[1].mesh, scene.boundaries[1].transform);
        const Coverage cov = checkCoverage(m->mesh, s, bspacing, 0.05f * bspacing);
        EXPECT_LE(cov.largestGap, 0.75 * bspacing)
            << c.name << ": gap " << cov.largestGap / bspacing << " spacing at " << cov.where.x << " "
            << cov.where.y << " " << cov.where.z;
        // On the surface (Akinci: offset 0): every sample within rounding of a triangle.
        const DistanceData d = buildDistance(m->mesh, DistanceOptions{true, true, 0.1f, 0.f});
        for (const Vec3& p : s) ASSERT_LT(d.field().signedDistance(p), 1e-5f) << c.name;
        std::printf("%-10s %6zu samples, largest gap %.3f spacing, mean nearest %.3f spacing\n",
                    c.name, s.size(), cov.largestGap / bspacing, cov.meanNearestSpacing / bspacing);
    }
    setCacheEnabled(true);
}

TEST(MeshSampling, OffsetBehindTheSurfaceAndThinParts) {
    setCacheEnabled(false);
    const float s = 0.02f, offset = 0.02f;
    // A sphere: samples `offset` inside, covering the offset surface.
    TriMesh sphere = makeSphere(0.3f, 4);
    analyzeMesh(sphere, "sphere");
    DistanceOptions o;
    o.exactBand = 0.1f;
    const DistanceData d = buildDistance(sphere, o);
    const MeshField f = d.field();
    SampleOptions so;
    so.spacing = s;
    so.offset = offset;
    const SurfaceSamples out = sampleSurface(sphere, so, &f);
    for (const Vec3& p : out.position) ASSERT_NEAR(f.signedDistance(p), -offset, 2e-4f);
    const Coverage cov = checkCoverage(sphere, out.position, s, 0.05f * s, offset, true);
    EXPECT_LE(cov.largestGap, 0.75 * s);
    // A plate thinner than twice the offset: no sample comes out of the other side.
    TriMesh plate = makeBox(Vec3{0, 0, 0}, Vec3{0.2f, 0.2f, 0.015f});
    analyzeMesh(plate, "plate");
    const DistanceData dp = buildDistance(plate, o);
    const MeshField fp = dp.field();
    const SurfaceSamples sp = sampleSurface(plate, so, &fp);
    EXPECT_GT(sp.thinned, 0u);
    for (const Vec3& p : sp.position) ASSERT_LT(fp.signedDistance(p), 0.f);
    setCacheEnabled(true);
}

TEST(MeshSampling, CountScalesWithAreaOverSpacingSquared) {
    const TriMesh meshes[] = {makeSphere(0.5f, 4), makeBox(Vec3{0, 0, 0}, Vec3{1, 0.7f, 0.4f}),
                              makeTorus(0.35f, 0.15f, 64, 32)};
    for (const TriMesh& m0 : meshes) {
        TriMesh m = m0;
        const MeshReport r = analyzeMesh(m, "m");
        double density[2];
        size_t counts[2];
        for (int k = 0; k < 2; ++k) {
            SampleOptions so;
            so.spacing = k == 0 ? 0.04f : 0.02f;
            counts[k] = sampleSurface(m, so, nullptr).position.size();
            density[k] = counts[k] / (r.area / (so.spacing * so.spacing));
        }
        EXPECT_NEAR(double(counts[1]) / counts[0], 4.0, 0.4);
        for (double x : density) {
            EXPECT_GT(x, 1.0);  // at least a square lattice's count
            EXPECT_LT(x, 1.8);
        }
    }
}

TEST(MeshSampling, SurfaceIdsFollowSharpEdges) {
    int groups = 0;
    surfaceGroups(makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1}), 30.f, groups);
    EXPECT_EQ(groups, 6);
    surfaceGroups(makeCylinder(0.5f, 1.f, 48), 30.f, groups);  // side (7.5° facets) + 2 caps
    EXPECT_EQ(groups, 3);
    surfaceGroups(makeSphere(0.5f, 3), 30.f, groups);
    EXPECT_EQ(groups, 1);
    surfaceGroups(makeCylinder(0.5f, 1.f, 8), 30.f, groups);  // 45° facets: each its own
    EXPECT_EQ(groups, 10);
    // Ids reach the loaded samples: box tank 0-5, the mesh cube 6-11.
    const std::string dir = test::tempDir("mesh_ids");
    writeObj(makeBox(Vec3{0.3f, 0.3f, 0.3f}, Vec3{0.5f, 0.5f, 0.5f}), dir + "/cube.obj");
    SceneDesc scene = loadScene(writeScene(
        dir, R"({"min": [0, 0, 0], "max": [1, 1, 1]}, {"type": "mesh", "mesh": "cube.obj", "orientation": "outside"})",
        R"({"min": [0.6, 0.6, 0.1], "max": [0.8, 0.8, 0.3]})"));
    // The ids are kept where planes are fitted to the samples, their one reader.
    scene.boundary.method = BoundaryMethod::Oger2006;
    scene.boundary.oger2006.planes = WallGeometry::Samples;
    Simulation sim(scene, Backend::Cpu);
    const BoundaryView v = sim.boundaryView();
    ASSERT_NE(v.surfaceId, nullptr);
    std::set<int> ids;
    for (int i = 0; i < v.n; ++i)
        if (v.boundaryId[i] == 1) ids.insert(v.surfaceId[i]);
    EXPECT_EQ(ids, (std::set<int>{6, 7, 8, 9, 10, 11}));
}

// ---------------------------------------------------------------------------------------------
// Fill

TEST(MeshFill, VolumeWithinThreePercent) {
    const std::string dir = test::tempDir("mesh_fill");
    const float s = 0.02f;
    writeObj(makeSphere(0.2f, 4), dir + "/sphere.obj");
    writeStl(makeTorus(0.3f, 0.1f, 64, 32), dir + "/torus.stl");
    for (const char* f : {"sphere.obj", "torus.stl"}) {
        FluidBlock b;
        b.mesh = dir + "/" + f;
        auto m = loadMesh(b.mesh, b.transform);
        const double v = fillMesh(b, s, 3).size() * double(s) * s * s;
        EXPECT_NEAR(v / m->report.volume, 1.0, 0.03) << f;
        std::printf("fill %-10s N s^3 / V = %.4f\n", f, v / m->report.volume);
    }
    // Through a scene: a sphere block in a box tank, and a box block minus a sphere obstacle
    // (particles closer than the clearance to a solid removed: expected = block - dilated sphere).
    const SceneDesc a = loadScene(writeScene(dir, R"({"min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]})",
                                             R"({"mesh": "sphere.obj"})"));
    Simulation simA(a, Backend::Cpu);
    EXPECT_NEAR(simA.fluidCount() * s * s * s / loadMesh(a.fluidBlocks[0].mesh, {})->report.volume, 1.0, 0.03);
    const SceneDesc b = loadScene(writeScene(
        dir, R"({"min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]}, {"type": "mesh", "mesh": "sphere.obj", "orientation": "outside"})",
        R"({"min": [-0.3, -0.3, -0.3], "max": [0.3, 0.3, 0.3]})"));
    Simulation simB(b, Backend::Cpu);
    const double clearance = simB.derived().fillClearance - 0.01 * s;
    const double expected = 0.6 * 0.6 * 0.6 - 4.0 / 3.0 * M_PI * std::pow(0.2 + clearance, 3);
    EXPECT_NEAR(simB.fluidCount() * s * s * s / expected, 1.0, 0.03);
    std::printf("fill box minus sphere: N s^3 / expected = %.4f\n", simB.fluidCount() * s * s * s / expected);
    // No particle starts inside or within the clearance of the obstacle.
    auto sph = loadMesh(b.boundaries[1].mesh, {});
    const DistanceData d = buildDistance(sph->mesh, DistanceOptions{false, true, 0.1f, 0.f});
    for (const Vec4& x : simB.state().x) ASSERT_GE(d.field().signedDistance(xyz(x)), clearance - 1e-6);
}

TEST(MeshFill, OpenMeshBlockIsAnError) {
    const std::string dir = test::tempDir("mesh_fill_open");
    writeObj(makeFunnel(0.2f, 0.05f, 0.2f, 24), dir + "/funnel.obj");
    const SceneDesc s = loadScene(writeScene(dir, R"({"min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]})",
                                             R"({"mesh": "funnel.obj"})"));
    try {
        Simulation sim(s, Backend::Cpu);
        FAIL() << "an open fluid block mesh was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("funnel.obj"), std::string::npos) << e.what();
    }
}

// ---------------------------------------------------------------------------------------------
// Scene keys and the cache

TEST(MeshScene, KeysPathsAndRoundTrip) {
    const std::string dir = test::tempDir("mesh_scene");
    fs::create_directories(dir + "/meshes");
    writeObj(makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1}), dir + "/meshes/cube.obj");
    auto expectError = [&](const std::string& boundaries, const std::string& needle) {
        try {
            loadScene(writeScene(dir, boundaries, R"({"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]})"));
            ADD_FAILURE() << "accepted: " << boundaries;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    expectError(R"({"type": "mesh", "mesh": "meshes/cube.obj", "transform": {"scal": [1, 1, 1]}})",
                "/boundaries/0/transform/scal");
    expectError(R"({"type": "mesh", "mesh": "meshes/cube.obj", "min": [0, 0, 0]})", "/boundaries/0/min");
    expectError(R"({"type": "mesh"})", "/boundaries/0/mesh");
    expectError(R"({"type": "mesh", "mesh": "meshes/nothere.obj"})", "nothere.obj");
    expectError(R"({"min": [0, 0, 0], "max": [1, 1, 1], "mesh": "meshes/cube.obj"})", "/boundaries/0/mesh");
    expectError(R"({"type": "mesh", "mesh": "meshes/cube.obj", "sides": "three"})", "/boundaries/0/sides");
    // Relative to the scene file, bounds from the transformed mesh; params.json reloads the same.
    const std::string path = writeScene(
        dir, R"({"type": "mesh", "mesh": "meshes/cube.obj", "orientation": "inside",
                 "transform": {"scale": [2, 1, 1], "translation": [0, 0, 1]}})",
        R"({"min": [0.1, 0.1, 1.1], "max": [0.5, 0.5, 1.5]})");
    const SceneDesc s = loadScene(path);
    EXPECT_TRUE(fs::path(s.boundaries[0].mesh).is_absolute());
    {  // a scene named by a relative path: the mesh path is still absolute
        const fs::path cwd = fs::current_path();
        fs::current_path(dir);
        const SceneDesc rel = loadScene("scene.json");
        fs::current_path(cwd);
        EXPECT_EQ(rel.boundaries[0].mesh, fs::path(dir + "/meshes/cube.obj").lexically_normal().string());
    }
    EXPECT_NEAR(s.boundaries[0].box.max.x, 2.f, 1e-6f);
    EXPECT_NEAR(s.boundaries[0].box.min.z, 1.f, 1e-6f);
    const Json j = sceneToJson(s);
    EXPECT_FALSE(j["boundaries"][0].contains("min"));
    EXPECT_FALSE(j["fluid_blocks"][0].contains("mesh"));
    const SceneDesc again = parseScene(j, "params.json");
    EXPECT_EQ(again.boundaries[0].mesh, s.boundaries[0].mesh);
    EXPECT_EQ(again.boundaries[0].box.max.x, s.boundaries[0].box.max.x);
    // Container mesh: the fluid inside it stays clear of its walls.
    Simulation sim(s, Backend::Cpu);
    EXPECT_GT(sim.fluidCount(), 0);
    EXPECT_EQ(sim.stats().penetrating, 0);
}

TEST(MeshCache, StoresReusesAndSkips) {
    const std::string dir = test::tempDir("mesh_cache");
    setenv("XDG_CACHE_HOME", dir.c_str(), 1);
    setCacheEnabled(true);
    writeObj(makeSphere(0.2f, 3), dir + "/s.obj");
    BoundaryDesc d;
    d.type = BoundaryShape::Mesh;
    d.mesh = dir + "/s.obj";
    d.orientation = Orientation::Outside;
    const MeshBoundary a = buildMeshBoundary(d, 0.02f, 0.f, 0.08f);
    size_t files = 0;
    for (auto& e : fs::directory_iterator(dir + "/orilla/samples")) files += e.path().extension() == ".bin";
    EXPECT_EQ(files, 1u);
    const MeshBoundary b = buildMeshBoundary(d, 0.02f, 0.f, 0.08f);
    ASSERT_EQ(a.samples.position.size(), b.samples.position.size());
    for (size_t i = 0; i < a.samples.position.size(); ++i)
        ASSERT_EQ(a.samples.position[i].x, b.samples.position[i].x);
    // Another spacing is another key; no cache writes nothing.
    setCacheEnabled(false);
    buildMeshBoundary(d, 0.03f, 0.f, 0.08f);
    files = 0;
    for (auto& e : fs::directory_iterator(dir + "/orilla/samples")) files += e.path().extension() == ".bin";
    EXPECT_EQ(files, 1u);
    setCacheEnabled(true);
    unsetenv("XDG_CACHE_HOME");
}

// ---------------------------------------------------------------------------------------------
// The command line

TEST(MeshInfo, ReportsWritesSamplesAndFailsCleanly) {
    const std::string dir = test::tempDir("mesh_info");
    const std::string box = test::sourcePath("assets/meshes/box.obj");
    std::string out;
    ASSERT_EQ(test::runOrilla("mesh-info " + box + " --spacing 0.05 --no-cache --write-samples " +
                                  dir + "/a.ply",
                              &out, "ORILLA_THREADS=1"),
              0)
        << out;
    EXPECT_NE(out.find("watertight:      yes"), std::string::npos) << out;
    EXPECT_NE(out.find("surface ids:     6"), std::string::npos) << out;
    EXPECT_NE(out.find("largest gap"), std::string::npos) << out;
    // The same samples at another thread count; in the mesh's own coordinates (the unit cube).
    ASSERT_EQ(test::runOrilla("mesh-info " + box + " --spacing 0.05 --no-cache --write-samples " +
                                  dir + "/b.ply",
                              &out, "ORILLA_THREADS=2"),
              0);
    const std::string a = test::readText(dir + "/a.ply");
    EXPECT_EQ(a, test::readText(dir + "/b.ply"));
    std::istringstream ply(a.substr(a.find("end_header\n") + 11));
    float x, y, z;
    size_t n = 0;
    while (ply >> x >> y >> z) {
        ++n;
        EXPECT_TRUE(x >= -1e-6f && x <= 1 + 1e-6f && y >= -1e-6f && y <= 1 + 1e-6f && z >= -1e-6f &&
                    z <= 1 + 1e-6f);
    }
    EXPECT_GT(n, 6 / (0.05 * 0.05));
    // Errors: a missing file, a file assimp cannot read; exit 1 with the file's name.
    EXPECT_EQ(test::runOrilla("mesh-info " + dir + "/none.stl --spacing 0.1", &out), 1);
    EXPECT_NE(out.find(dir + "/none.stl"), std::string::npos) << out;
    std::ofstream(dir + "/junk.ply") << "ply\nformat nonsense\n";
    EXPECT_EQ(test::runOrilla("mesh-info " + dir + "/junk.ply --spacing 0.1", &out), 1);
    EXPECT_NE(out.find("junk.ply"), std::string::npos) << out;
    // A scene naming a missing mesh: the scene file, the pointer and the mesh file.
    const std::string scene = writeScene(dir, R"({"type": "mesh", "mesh": "gone.obj"})",
                                         R"({"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]})");
    EXPECT_EQ(test::runOrilla("run " + scene + " --steps 1 --out " + dir + "/o", &out), 1);
    EXPECT_NE(out.find("/boundaries/0/mesh"), std::string::npos) << out;
    EXPECT_NE(out.find("gone.obj"), std::string::npos) << out;
}
