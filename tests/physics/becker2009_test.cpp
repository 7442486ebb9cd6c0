// Physics tests of the Becker 2009 direct forcing (docs/baselines.md, "Becker 2009"): shots at 3
// supports per step into a floor and through a thin plate do not tunnel (the swept plane test),
// restitution and slip act on the normal and tangential velocity as defined, and in a resting tank
// the direct-forcing force on the walls carries the fluid's weight.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

constexpr float kSpacing = 0.02f, kRf = 0.5f * kSpacing;


SceneDesc baseScene(int dimension, float dt, bool gravity) {
    SceneDesc s;
    s.name = "becker_test";
    s.dimension = dimension;
    s.fluid.spacing = kSpacing;
    if (!gravity) s.fluid.gravity = Vec3{};
    s.solver.soundSpeed = 20.f;
    s.time.step = TimeStep::Fixed;
    s.time.dt = dt;
    s.boundary.method = BoundaryMethod::Becker2009;
    s.limits.maxSpeedFactor = 100.f;  // 144 m/s is 7 c0: a shot, not a divergence
    s.limits.maxLostFraction = 1.f;   // a crushed blob may splash out of the domain
    return s;
}

TEST(Becker2009Shots, ParticlesAtThreeSupportsPerStepStopAtAFloorAndAThinPlate) {
    // A 3 x 3 (x 3) blob shot straight and at 45 degrees at 3 support radii per step, once at the
    // floor of a container and once at a plate 1 dp thick standing in the open: the planes are
    // taken at the segment's first point within the support, so a step that starts far above the
    // plate and ends below it is still caught; with the exact planes and with those fitted to
    // the samples.
    for (WallGeometry planes : {WallGeometry::Exact, WallGeometry::Samples})
    for (int dim : {2, 3})
        for (bool plate : {false, true})
            for (float deg : {0.f, 45.f}) {
                SceneDesc s = baseScene(dim, 1e-3f, false);
                s.boundary.becker2009.planes = planes;
                const float h = 2.4f * kSpacing, speed = 3.f * h / s.time.dt;
                const float a = deg * 3.14159265f / 180.f;
                const Vec3 v{speed * std::sin(a), 0.f, -speed * std::cos(a)};
                const float side = 3 * kSpacing;
                const Vec3 lo{0.f, 0.f, 0.15f};
                s.fluidBlocks.push_back(
                    test::boxBlock(Box{lo, lo + Vec3{side, dim == 3 ? side : 0.f, side}}, v));
                if (plate)
                    s.boundaries.push_back(test::boxWall("plate", Box{Vec3{-1.f, -1.f, -kSpacing}, Vec3{1.f, 1.f, 0.f}},
                                                {"-x", "+x", "-y", "+y", "-z", "+z"}, Orientation::Outside));
                else
                    s.boundaries.push_back(test::boxWall("floor", Box{Vec3{-1.f, -1.f, 0.f}, Vec3{1.f, 1.f, 1.f}},
                                                {"-z"}, Orientation::Inside));
                s.domain = Box{Vec3{-1.1f, -1.1f, -0.5f}, Vec3{1.1f, 1.1f, 1.1f}};
                Simulation sim(s, Backend::Cpu);
                long worst = 0;
                double contacts = 0;
                for (int step = 0; step < 12; ++step) {
                    sim.step();
                    worst = std::max(worst, sim.stats().penetrating);
                    contacts += sim.stats().modelMetrics[0];  // becker_contacts
                }
                std::printf("  planes %s, %d-D, %s, %g deg, %d particles at %.0f m/s: max penetrating %ld\n",
                            enumName(planes), dim, plate ? "plate" : "floor", deg, sim.fluidCount(), speed, worst);
                EXPECT_EQ(worst, 0) << enumName(planes) << " " << dim << "-D " << (plate ? "plate " : "floor ") << deg << " deg";
                EXPECT_GT(contacts, 0) << "the direct forcing never fired";
            }
}

TEST(Becker2009Contact, RestitutionAndSlipScaleTheNormalAndTangentialVelocity) {
    // A lone particle (no neighbours, no pressure, no gravity) that reaches the contact distance
    // d_c = R_f within the step: it ends at d_c with -eps v_n and c_slip v_t.
    for (float eps : {0.f, 0.5f})
        for (float slip : {1.f, 0.25f}) {
            SceneDesc s = baseScene(2, 1e-3f, false);
            s.boundary.becker2009.restitution = eps;
            s.boundary.becker2009.slip = slip;
            const Vec3 v{0.3f, 0.f, -1.f};
            const float z = kRf + 0.5f * 1.f * s.time.dt;  // half a step above contact
            s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.f, 0.f, z - kRf}, Vec3{kSpacing, 0.f, z + kRf}}, v));
            s.boundaries.push_back(test::boxWall("floor", Box{Vec3{-1.f, 0.f, 0.f}, Vec3{1.f, 0.f, 1.f}}, {"-z"}, Orientation::Inside));
            s.domain = Box{Vec3{-1.1f, 0.f, -0.5f}, Vec3{1.1f, 0.f, 1.1f}};
            Simulation sim(s, Backend::Cpu);
            ASSERT_EQ(sim.fluidCount(), 1);
            sim.step();
            const SimState st = sim.state();
            SCOPED_TRACE("eps " + std::to_string(eps) + ", slip " + std::to_string(slip));
            EXPECT_NEAR(st.x[0].z, kRf, 1e-6f);
            EXPECT_NEAR(st.v[0].z, eps * 1.f, 1e-5f);
            EXPECT_NEAR(st.v[0].x, slip * 0.3f, 1e-5f);
            EXPECT_EQ(sim.stats().modelMetrics[0], 1.0);
        }
}

TEST(Becker2009Tank, DirectForcingOnTheWallsCarriesTheFluidsWeight) {
    // The resting tank preset (2-D, H/dp = 30): the time-averaged direct-forcing force of the
    // fluid on the walls, 1.5-2.5 s, against the fluid's weight (measured: 1.00003).
    const SceneDesc scene = test::loadPreset("hydrostatic", {"boundary.method=becker2009"});
    Simulation sim(scene, Backend::Cpu);
    double sum = 0, sideways = 0;
    long samples = 0, worst = 0;
    while (sim.time() < 2.5) {
        sim.step();
        worst = std::max(worst, sim.stats().penetrating);
        if (sim.time() < 1.5) continue;
        sideways += sim.stats().modelMetrics[1];
        sum += sim.stats().modelMetrics[3];
        ++samples;
    }
    ASSERT_GT(samples, 50);
    const double weight = sim.fluidCount() * double(sim.derived().mass) * 9.81;
    const double ratio = -sum / samples / weight;
    std::printf("  wall force / weight: %.5f (horizontal %.2e of the weight)\n", ratio,
                sideways / samples / weight);
    EXPECT_NEAR(ratio, 1.0, 0.005);
    EXPECT_LT(std::fabs(sideways / samples / weight), 0.005);
    EXPECT_EQ(worst, 0);
}

}  // namespace
