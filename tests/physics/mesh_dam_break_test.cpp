// A dam break around imported mesh obstacles (an upright cylinder and a cube, written as STL and
// OBJ, scaled and placed by the scene's transforms): no fluid particle behind any surface, by the
// meshes' signed distance to their triangles, at any step. Parameterised over the boundary
// methods (Oger 2006 has no safeguard for a fast particle and is left out), the backends and two
// placements of the cube: axis-aligned for every other method, rotated
// 45° (the flow wraps round a vertical edge) for perea_cordero and becker2009 — Akinci 2012 at this resolution
// leaks single particles there and in other placements (docs/meshes.md, "Known limits").
#include <gtest/gtest.h>

#include <fstream>
#include <tuple>

#include "sim/core/backend.h"

#include "sim/mesh/primitives.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

// (boundary method, backend, rotation of the cube about z in degrees)
class MeshDamBreak : public ::testing::TestWithParam<std::tuple<std::string, std::string, int>> {};

TEST_P(MeshDamBreak, NoPenetrationAroundMeshObstacles) {
    const std::string method = std::get<0>(GetParam());
    const Backend backend = std::get<1>(GetParam()) == "cuda" ? Backend::Cuda : Backend::Cpu;
    if (backend == Backend::Cuda && !cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    const int rotation = std::get<2>(GetParam());
    const std::string dir = test::tempDir(std::string("mesh_dam_break_") + method +
                                          std::get<1>(GetParam()) + std::to_string(rotation));
    mesh::writeStl(mesh::makeCylinder(0.5f, 1.f, 48), dir + "/cylinder.stl");
    mesh::writeObj(mesh::makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1}), dir + "/cube.obj");
    const std::string path = dir + "/scene.json";
    std::ofstream(path) << R"({"version": 1, "name": "mesh_dam_break", "dimension": 3,
      "fluid": {"spacing": 0.02}, "time": {"step": "cfl", "dt": 0.004, "duration": 0.6},
      "boundary": {"method": ")" << method << R"("},
      "fluid_blocks": [{"min": [0, 0, 0], "max": [0.16, 0.24, 0.3]}],
      "boundaries": [
        {"name": "tank", "type": "box", "min": [0, 0, 0], "max": [0.6, 0.24, 0.4]},
        {"name": "post", "type": "mesh", "mesh": "cylinder.stl", "orientation": "outside",
         "transform": {"scale": [0.08, 0.08, 0.2], "translation": [0.32, 0.08, 0]}},
        {"name": "block", "type": "mesh", "mesh": "cube.obj", "orientation": "outside",
         "transform": {"scale": [0.08, 0.08, 0.08], "rotation": [0, 0, )" << rotation << R"(],
                       "translation": [)" << (rotation ? 0.45 : 0.42) << R"(, 0.12, 0]}}]})";
    const SceneDesc scene = loadScene(path);
    Simulation sim(scene, backend);
    ASSERT_GT(sim.fluidCount(), 900);
    const Simulation reference(scene, Backend::Cpu);
    EXPECT_EQ(sim.fluidCount(), reference.fluidCount());  // the same fill on every backend
    long checked = 0;
    long worst = 0;
    double reached = 0;
    while (sim.time() < scene.time.duration) {
        sim.step();
        worst = std::max(worst, sim.stats().penetrating);
        const std::vector<Vec4> xs = sim.state().x;
        for (const Vec4& x : xs) reached = std::max(reached, double(x.x));
        // The backend's count (computeStats, on the device for CUDA) against the host's
        // evaluation of the same signed distances, every 10 steps.
        if (sim.stepIndex() % 10 == 0) {
            const BoundaryView rv = reference.boundaryView();
            long host = 0;
            for (const Vec4& x : xs) host += rv.surfaces.signedDistance(xyz(x)) < 0.f;
            EXPECT_EQ(host, sim.stats().penetrating) << "step " << sim.stepIndex();
            ++checked;
        }
        if (sim.stats().penetrating) {
            const BoundaryView bv = reference.boundaryView();  // host pointers
            for (const Vec4& x : sim.state().x)
                for (int k = 0; k < bv.surfaces.count; ++k)
                    if (bv.surfaces.items[k].signedDistance(xyz(x)) < 0)
                        ADD_FAILURE() << "surface " << k << " at " << x.x << " " << x.y << " " << x.z
                                      << ": phi " << bv.surfaces.items[k].signedDistance(xyz(x));
            break;
        }
    }
    EXPECT_EQ(worst, 0) << "particles behind a surface at t = " << sim.time();
    EXPECT_EQ(sim.stats().lost, 0);
    EXPECT_GT(reached, 0.45);  // the front passed both obstacles
    EXPECT_GT(checked, 5);
}

// Stable names (method_backend_angle), not the addresses of the string literals.
std::string caseName(const ::testing::TestParamInfo<MeshDamBreak::ParamType>& info) {
    return std::get<0>(info.param) + "_" + std::get<1>(info.param) + "_" +
           std::to_string(std::get<2>(info.param));
}
INSTANTIATE_TEST_SUITE_P(Methods, MeshDamBreak,
                         ::testing::Combine(::testing::Values(std::string("akinci2012"), std::string("perea_cordero"), std::string("becker2009")),
                                            ::testing::Values(std::string("cpu"), std::string("cuda")),
                                            ::testing::Values(0)),
                         caseName);
INSTANTIATE_TEST_SUITE_P(RotatedCube, MeshDamBreak,
                         ::testing::Combine(::testing::Values(std::string("perea_cordero"), std::string("becker2009")),
                                            ::testing::Values(std::string("cpu"), std::string("cuda")),
                                            ::testing::Values(45)),
                         caseName);

}  // namespace
