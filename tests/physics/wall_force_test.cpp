// The wall_force probe (sim/probes.h): the wall sensor (Adami et al. 2012, eq. 27) integrated
// over a wall patch. In the 2-D resting tank (H/dp = 20, the validation scene, averaged over
// 1.75-2.5 s): a dry patch reads exactly 0; over the floor, where the pressure is uniform, a patch
// reads its length times the sensor at its centre; on a side wall, where it grows with depth, the
// integral is the hydrostatic rho0 g h^2 / 2 of the measured surface h. What it does not show:
// the floor force against the fluid's weight is a validation check (orilla validate,
// hydrostatic_2d), reported per method, not asserted here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "sim/core/error.h"
#include "sim/probes.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

ProbeDesc probe(const std::string& name, ProbeType type, Vec3 at, Vec3 normal = {}, float halfWidth = 0) {
    ProbeDesc p;
    p.name = name, p.type = type, p.position = at, p.normal = normal, p.halfWidth = halfWidth;
    return p;
}

TEST(WallForce, IntegratesTheWallSensorOverItsPatch) {
    SceneDesc s = loadScene(test::sourcePath("assets/scenes/validation/hydrostatic_2d.json"),
                            {"fluid.spacing=0.015", "boundary.method=perea_cordero"});
    s.probes = {probe("dry", ProbeType::WallForce, {0.f, 0.f, 0.4f}, {1, 0, 0}, 0.02f),
                probe("floor_mid", ProbeType::WallForce, {0.3f, 0.f, 0.f}, {0, 0, 1}, 0.1f),
                probe("sensor_mid", ProbeType::WallPressure, {0.3f, 0.f, 0.f}, {0, 0, 1}),
                probe("side", ProbeType::WallForce, {0.f, 0.f, 0.2f}, {1, 0, 0}, 0.2f),  // z 0 to 0.4: the whole wetted wall
                probe("surface", ProbeType::Height, {0.3f, 0.f, 0.f})};
    Simulation sim(s, Backend::Cpu);
    const ProbeSet probes(s);
    double sum[5] = {};
    long n = 0;
    while (sim.time() < s.time.duration) {
        sim.step();
        if (sim.evalTime() < 1.75) continue;
        const std::vector<double> v = probes.sample(sim);
        EXPECT_EQ(v[0], 0.0) << "a dry patch carries no force";
        for (int i = 0; i < 5; ++i) sum[i] += v[i];
        ++n;
    }
    ASSERT_GT(n, 10);
    const double mid = sum[1] / n, sensor = sum[2] / n, side = sum[3] / n, h = sum[4] / n;
    const double rho0 = s.fluid.restDensity, g = 9.81;
    std::printf("  floor patch / (0.2 m x centre sensor) = %.4f; side force / (rho0 g h^2 / 2) = %.4f (h = %.4f m)\n",
                mid / (0.2 * sensor), side / (0.5 * rho0 * g * h * h), h);
    EXPECT_NEAR(mid / (0.2 * sensor), 1.0, 0.01);  // measured 1.00000
    EXPECT_NEAR(side / (0.5 * rho0 * g * h * h), 1.0, 0.02);  // measured 0.9948
}

TEST(WallForce, NeedsItsPatchHalfWidth) {
    const std::string dir = test::tempDir("wall_force_bad");
    const std::string path = dir + "/scene.json";
    std::ofstream(path) << R"j({"version": 1, "dimension": 2, "fluid": {"spacing": 0.02},
      "fluid_blocks": [{"min": [0, 0, 0], "max": [0.2, 0, 0.2]}],
      "boundaries": [{"type": "box", "min": [0, 0, 0], "max": [0.4, 0, 0.4]}],
      "probes": [{"name": "f", "type": "wall_force", "position": [0.1, 0, 0]}]})j";
    try {
        loadScene(path);
        FAIL() << "accepted a wall_force without half_width";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("/probes/0/half_width"), std::string::npos) << e.what();
    }
}

}  // namespace
