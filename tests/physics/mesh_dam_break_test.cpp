// A dam break around imported mesh obstacles (an upright cylinder and a rotated cube, written
// as STL and OBJ and loaded through the scene file): no fluid particle behind any surface, by the
// meshes' signed distance to their triangles, at any step. Parameterised over the boundary
// methods.
#include <gtest/gtest.h>

#include <fstream>

#include "sim/mesh/primitives.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

class MeshDamBreak : public ::testing::TestWithParam<const char*> {};

TEST_P(MeshDamBreak, NoPenetrationAroundMeshObstacles) {
    const std::string dir = test::tempDir(std::string("mesh_dam_break_") + GetParam());
    mesh::writeStl(mesh::makeCylinder(0.5f, 1.f, 48), dir + "/cylinder.stl");
    mesh::writeObj(mesh::makeBox(Vec3{0, 0, 0}, Vec3{1, 1, 1}), dir + "/cube.obj");
    const std::string path = dir + "/scene.json";
    std::ofstream(path) << R"({"version": 1, "name": "mesh_dam_break", "dimension": 3,
      "fluid": {"spacing": 0.02}, "time": {"step": "cfl", "dt": 0.004, "duration": 0.6},
      "boundary": {"method": ")" << GetParam() << R"("},
      "fluid_blocks": [{"min": [0, 0, 0], "max": [0.16, 0.24, 0.3]}],
      "boundaries": [
        {"name": "tank", "type": "box", "min": [0, 0, 0], "max": [0.6, 0.24, 0.4]},
        {"name": "post", "type": "mesh", "mesh": "cylinder.stl", "orientation": "outside",
         "transform": {"scale": [0.08, 0.08, 0.2], "translation": [0.32, 0.08, 0]}},
        {"name": "block", "type": "mesh", "mesh": "cube.obj", "orientation": "outside",
         "transform": {"scale": [0.08, 0.08, 0.08], "rotation": [0, 0, 45],
                       "translation": [0.45, 0.12, 0]}}]})";
    const SceneDesc scene = loadScene(path);
    Simulation sim(scene, Backend::Cpu);
    ASSERT_GT(sim.fluidCount(), 900);
    long worst = 0;
    double reached = 0;
    while (sim.time() < scene.time.duration) {
        sim.step();
        worst = std::max(worst, sim.stats().penetrating);
        for (const Vec4& x : sim.state().x) reached = std::max(reached, double(x.x));
        if (sim.stats().penetrating) {
            const BoundaryView bv = sim.boundaryView();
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
}

INSTANTIATE_TEST_SUITE_P(Methods, MeshDamBreak, ::testing::Values("akinci2012", "perea_cordero"));

}  // namespace
