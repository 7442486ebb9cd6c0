// Surface meshes (--export surface.ply,surface.obj; sim/export/surface_mesh.h): a ball of
// particles gives a closed, consistently wound mesh (read back by assimp from PLY and OBJ) that
// encloses the fluid's volume, with its vertices near the ball's radius and normals outward; a
// run's meshes are bit-identical at 1 and 2 CPU threads, listed in run.json and continued by
// --resume; a 2-D scene is refused; with a CUDA device, CPU and CUDA meshes agree.
#include <gtest/gtest.h>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "sim/core/backend.h"
#include "sim/core/error.h"
#include "sim/export/surface_mesh.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The lattice points (spacing dp) within radius r of centre: a ball of fluid at rest.
std::vector<Vec4> ball(Vec3 centre, float r, float dp) {
    std::vector<Vec4> x;
    const int m = int(std::ceil(r / dp)) + 1;
    for (int k = -m; k <= m; ++k)
        for (int j = -m; j <= m; ++j)
            for (int i = -m; i <= m; ++i) {
                const Vec3 d{i * dp, j * dp, k * dp};
                if (length(d) <= r) x.push_back(toVec4(centre + d));
            }
    return x;
}

struct Mesh {
    std::vector<Vec3> vertices, normals;
    std::vector<uint32_t> triangles;
};

Mesh readWithAssimp(const std::string& path) {
    Mesh m;
    Assimp::Importer importer;
    // OBJ faces are read as separate corners; joining identical vertices (position and normal)
    // gives back the file's shared vertices.
    const aiScene* scene = importer.ReadFile(path, aiProcess_JoinIdenticalVertices);
    if (!scene || scene->mNumMeshes != 1) {
        ADD_FAILURE() << path << ": " << importer.GetErrorString();
        return m;
    }
    const aiMesh* a = scene->mMeshes[0];
    if (!a->HasNormals()) ADD_FAILURE() << path << ": no normals";
    for (unsigned v = 0; v < a->mNumVertices; ++v) {
        m.vertices.push_back(Vec3{a->mVertices[v].x, a->mVertices[v].y, a->mVertices[v].z});
        if (a->HasNormals()) m.normals.push_back(Vec3{a->mNormals[v].x, a->mNormals[v].y, a->mNormals[v].z});
    }
    for (unsigned f = 0; f < a->mNumFaces; ++f) {
        if (a->mFaces[f].mNumIndices != 3) {
            ADD_FAILURE() << path << ": a face of " << a->mFaces[f].mNumIndices << " corners";
            continue;
        }
        for (int c = 0; c < 3; ++c) m.triangles.push_back(a->mFaces[f].mIndices[c]);
    }
    return m;
}

// Closed and consistently wound: every directed edge once, and its reverse once (so every
// undirected edge belongs to exactly two triangles, traversed in opposite directions).
void expectClosedAndOriented(const Mesh& m, const std::string& what) {
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (size_t t = 0; t + 2 < m.triangles.size(); t += 3)
        for (int e = 0; e < 3; ++e) ++directed[{m.triangles[t + e], m.triangles[t + (e + 1) % 3]}];
    size_t repeated = 0, unmatched = 0;
    for (const auto& [edge, count] : directed) {
        repeated += count != 1;
        const auto back = directed.find({edge.second, edge.first});
        unmatched += back == directed.end() || back->second != 1;
    }
    EXPECT_GT(directed.size(), 0u) << what;
    EXPECT_EQ(repeated, 0u) << what << ": directed edges used twice (inconsistent winding)";
    EXPECT_EQ(unmatched, 0u) << what << ": edges without their opposite (holes)";
}

// The vertex normals (the field's gradient) agree with the winding: every triangle's geometric
// normal points the way its vertices' normals do.
void expectNormalsAgreeWithWinding(const Mesh& m, const std::string& what) {
    size_t against = 0;
    for (size_t t = 0; t + 2 < m.triangles.size(); t += 3) {
        const uint32_t a = m.triangles[t], b = m.triangles[t + 1], c = m.triangles[t + 2];
        const Vec3 face = cross(m.vertices[b] - m.vertices[a], m.vertices[c] - m.vertices[a]);
        against += dot(face, m.normals[a] + m.normals[b] + m.normals[c]) < 0;
    }
    EXPECT_EQ(against, 0u) << what << ": triangles whose winding disagrees with their vertex normals";
}

// Enclosed volume by the divergence theorem (positive for outward winding).
double volumeOf(const Mesh& m) {
    double v = 0;
    for (size_t t = 0; t + 2 < m.triangles.size(); t += 3) {
        const Vec3 a = m.vertices[m.triangles[t]], b = m.vertices[m.triangles[t + 1]],
                   c = m.vertices[m.triangles[t + 2]];
        v += (double(a.x) * (double(b.y) * c.z - double(b.z) * c.y) -
              double(a.y) * (double(b.x) * c.z - double(b.z) * c.x) +
              double(a.z) * (double(b.x) * c.y - double(b.y) * c.x)) /
             6.0;
    }
    return v;
}

}  // namespace

// A ball of radius 10 spacings (4 145 particles): the volume of N spacing^3 within 2 %, every
// vertex within 0.4 spacing of the equivalent ball's radius (rms 0.15), normals and windings
// outward, and the same mesh from PLY and from OBJ.
TEST(SurfaceMesh, BallIsClosedWithTheFluidsVolume) {
    const float dp = 0.02f;
    const Vec3 centre{0.5f, 0.4f, 0.3f};
    const std::vector<Vec4> x = ball(centre, 10 * dp, dp);
    SurfaceParams params;
    params.spacing = dp;
    SurfaceMesh mesh = extractSurface(Backend::Cpu, x.data(), int(x.size()), params);
    ASSERT_GT(mesh.triangleCount(), 1000u);
    const std::string dir = test::tempDir("surface_ball");
    writeSurfacePly(dir + "/ball.ply", mesh, params);
    writeSurfaceObj(dir + "/ball.obj", mesh, params);

    const double fluidVolume = double(x.size()) * dp * dp * dp;
    const double radius = std::cbrt(3 * fluidVolume / (4 * kPi));
    for (const char* file : {"ball.ply", "ball.obj"}) {
        SCOPED_TRACE(file);
        const Mesh m = readWithAssimp(dir + "/" + file);
        ASSERT_EQ(m.vertices.size(), mesh.vertices.size());
        ASSERT_EQ(m.triangles.size(), mesh.triangles.size());
        expectClosedAndOriented(m, file);
        expectNormalsAgreeWithWinding(m, file);
        const double volume = volumeOf(m);
        EXPECT_NEAR(volume / fluidVolume, 1.0, 0.02) << "mesh " << volume << " m^3, fluid " << fluidVolume;
        double worstRadius = 0, worstNormal = 1, sum2 = 0;
        for (size_t v = 0; v < m.vertices.size(); ++v) {
            const Vec3 d = m.vertices[v] - centre;
            worstRadius = std::max(worstRadius, std::fabs(length(d) - radius) / dp);
            sum2 += std::pow((length(d) - radius) / dp, 2);
            worstNormal = std::min(worstNormal, double(dot(m.normals[v], d / length(d))));
            EXPECT_NEAR(length(m.normals[v]), 1.f, 1e-5f);
        }
        // The lattice's steps on a sphere of 10 spacings show as bumps of a third of a spacing.
        const double rms = std::sqrt(sum2 / m.vertices.size());
        EXPECT_LT(worstRadius, 0.4) << "vertex distance from the equivalent radius, in spacings";
        EXPECT_LT(rms, 0.15) << "rms vertex distance from the equivalent radius, in spacings";
        EXPECT_GT(worstNormal, 0.9) << "the vertex normal least aligned with the radial direction";
        size_t inward = 0;
        for (size_t t = 0; t < m.triangles.size(); t += 3) {
            const Vec3 a = m.vertices[m.triangles[t]], b = m.vertices[m.triangles[t + 1]],
                       c = m.vertices[m.triangles[t + 2]];
            inward += dot(cross(b - a, c - a), (a + b + c) * (1.f / 3) - centre) < 0;
        }
        EXPECT_EQ(inward, 0u) << "triangles wound inward";
        std::printf(
            "[ measured ] %s (%zu particles): %zu vertices, %zu triangles, volume / N dp^3 = %.5f, largest "
            "|r - R| = %.3f dp (rms %.3f), least normal . radial = %.4f\n",
            file, x.size(), m.vertices.size(), m.triangles.size() / 3, volume / fluidVolume, worstRadius, rms,
            worstNormal);
    }
    // PLY is binary: what assimp reads is the mesh bit for bit.
    const Mesh ply = readWithAssimp(dir + "/ball.ply");
    ASSERT_EQ(ply.vertices.size(), mesh.vertices.size());
    EXPECT_EQ(std::memcmp(ply.vertices.data(), mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3)), 0);
}

// Two drops apart give two closed pieces and nothing between them; no particles, no mesh.
TEST(SurfaceMesh, SeparateDropsAreSeparateClosedPieces) {
    const float dp = 0.02f;
    std::vector<Vec4> x = ball(Vec3{0.2f, 0.2f, 0.2f}, 3 * dp, dp);
    const size_t first = x.size();
    const std::vector<Vec4> other = ball(Vec3{0.6f, 0.2f, 0.2f}, 3 * dp, dp);
    x.insert(x.end(), other.begin(), other.end());
    SurfaceParams params;
    params.spacing = dp;
    const SurfaceMesh mesh = extractSurface(Backend::Cpu, x.data(), int(x.size()), params);
    Mesh m{mesh.vertices, mesh.normals, mesh.triangles};
    expectClosedAndOriented(m, "two drops");
    size_t left = 0, right = 0, between = 0;
    for (const Vec3& v : m.vertices) {
        left += v.x < 0.3f;
        right += v.x > 0.5f;
        between += v.x >= 0.3f && v.x <= 0.5f;
    }
    EXPECT_GT(left, 100u);
    EXPECT_GT(right, 100u);
    EXPECT_EQ(between, 0u);
    // (Drops of 3 spacings lose a sixth of their volume to the field's smoothing: the 0.5 level of
    // a smoothed ball lies inside it by about the kernel's variance over the radius; docs/rendering.md.)
    std::printf("[ measured ] drops of radius 3 dp: volume / N dp^3 = %.4f\n",
                volumeOf(m) / (double(2 * first) * dp * dp * dp));
    EXPECT_EQ(extractSurface(Backend::Cpu, x.data(), 0, params).triangleCount(), 0u);
}

// A run's surface meshes: the same bytes at 1 and 2 CPU threads, frame 0 (the dam break's resting
// block) closed with the block's volume less its rounded edges, listed in run.json, continued by
// --resume to the uninterrupted run's files; a 2-D scene and an unknown surface format are refused.
TEST(SurfaceMesh, RunExportsAreBitIdenticalAtAnyThreadCount) {
    const std::string one = test::tempDir("surface_run1"), two = test::tempDir("surface_run2");
    const std::string base = "run " + test::presetPath("dam_break") +
                             " --set fluid.spacing=0.04 --set output.fps=200 --quiet "
                             "--export surface.ply,surface.obj,vtu";
    const std::string run = base + " --steps 12";
    std::string log;
    ASSERT_EQ(test::runOrilla(run + " --out " + one, &log, "ORILLA_THREADS=1"), 0) << log;
    ASSERT_EQ(test::runOrilla(run + " --out " + two, &log, "ORILLA_THREADS=2"), 0) << log;
    size_t meshes = 0;
    for (const auto& e : fs::directory_iterator(one + "/exports")) {
        const std::string name = e.path().filename().string();
        if (name.rfind("surface_", 0) != 0) continue;
        ++meshes;
        ASSERT_TRUE(fs::exists(two + "/exports/" + name)) << name;
        EXPECT_TRUE(test::readText(e.path().string()) == test::readText(two + "/exports/" + name))
            << name << " differs between 1 and 2 threads";
    }
    EXPECT_GE(meshes, 4u);  // frames 0 and 1 at least, PLY and OBJ

    // Resumed halfway (the numbering goes on; a stray later frame of an abandoned continuation
    // goes), the folder ends as the uninterrupted run's.
    const std::string part = test::tempDir("surface_part");
    ASSERT_EQ(test::runOrilla(base + " --steps 6 --out " + part, &log), 0) << log;
    fs::copy_file(part + "/exports/surface_00000.obj", part + "/exports/surface_00077.obj");
    ASSERT_EQ(test::runOrilla(run + " --resume " + part, &log), 0) << log;
    size_t same = 0, files = 0;
    for (const auto& e : fs::directory_iterator(part + "/exports")) {
        const std::string name = e.path().filename().string();
        ++files;
        same += fs::exists(one + "/exports/" + name) &&
                test::readText(e.path().string()) == test::readText(one + "/exports/" + name);
    }
    EXPECT_EQ(same, files) << "files of the resumed run that differ from the uninterrupted run's";
    EXPECT_FALSE(fs::exists(part + "/exports/surface_00077.obj"));

    const Json info = Json::parse(test::readText(one + "/run.json"));
    const Json formats = info.at("exports").at("formats");
    EXPECT_NE(std::find(formats.begin(), formats.end(), "surface.ply"), formats.end());
    EXPECT_NE(std::find(formats.begin(), formats.end(), "surface.obj"), formats.end());
    EXPECT_EQ(info.at("exports").at("surface").at("iso").get<double>(), 0.5);

    const SceneDesc scene = loadScene(one + "/params.json", {});
    const Mesh m = readWithAssimp(one + "/exports/surface_00000.ply");
    expectClosedAndOriented(m, "frame 0");
    expectNormalsAgreeWithWinding(m, "frame 0");
    expectNormalsAgreeWithWinding(readWithAssimp(one + "/exports/surface_00001.obj"), "frame 1");
    const double fluidVolume =
        info.at("fluid_particles").get<double>() * std::pow(double(scene.fluid.spacing), 3);
    // A block of about 7 x 10 x 12 spacings: its twelve edges and eight corners, rounded by the field,
    // take 7 % (the ball above, without edges, is within 2 %).
    EXPECT_NEAR(volumeOf(m) / fluidVolume, 0.93, 0.02);
    std::printf("[ measured ] dam break frame 0: volume / N dp^3 = %.4f\n", volumeOf(m) / fluidVolume);

    EXPECT_EQ(test::runOrilla("run " + test::presetPath("hydrostatic") +
                                  " --steps 1 --quiet --export surface.ply "
                                  "--out " +
                                  test::tempDir("surface_2d"),
                              &log),
              1);
    EXPECT_NE(log.find("needs a 3-D scene"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla(run + " --export surface.stl --out " + one + "/bad", &log), 2);
    EXPECT_NE(log.find("unknown format 'surface.stl'"), std::string::npos) << log;
}

// The same state's surface on the CPU and on CUDA (skipped without a device): both closed and
// outward, the same number of triangles within 0.5 % (the GPU's fused multiply-adds move node
// values by rounding, which flips the few nodes within it of the iso level) and volumes within
// 1e-3; and twice on CUDA the same mesh bit for bit (no atomics anywhere).
TEST(SurfaceMesh, CpuAndCudaAgree) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.015"});
    Simulation cpu(scene, Backend::Cpu), gpu(scene, Backend::Cuda);
    for (int i = 0; i < 40; ++i) cpu.step();
    gpu.setState(cpu.state());
    const SurfaceMesh a = fluidSurface(cpu), b = fluidSurface(gpu), again = fluidSurface(gpu);
    const Mesh ma{a.vertices, a.normals, a.triangles}, mb{b.vertices, b.normals, b.triangles};
    expectClosedAndOriented(ma, "cpu");
    expectClosedAndOriented(mb, "cuda");
    expectNormalsAgreeWithWinding(mb, "cuda");
    EXPECT_NEAR(double(b.triangleCount()) / a.triangleCount(), 1.0, 5e-3);
    EXPECT_NEAR(volumeOf(mb) / volumeOf(ma), 1.0, 1e-3);
    EXPECT_TRUE(again.vertices.size() == b.vertices.size() && again.triangles == b.triangles &&
                std::memcmp(again.vertices.data(), b.vertices.data(), b.vertices.size() * sizeof(Vec3)) == 0);
    std::printf("[ measured ] cpu %zu triangles, cuda %zu; volume ratio %.6f\n", a.triangleCount(),
                b.triangleCount(), volumeOf(mb) / volumeOf(ma));
}
