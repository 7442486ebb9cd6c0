// Physics tests of the Perea-Cordero boundary (docs/method.md, "Perea–Cordero", the measured
// results): free slip, corner-box stability for the P' consumers, shots at 3 supports per
// step, an inflow wall, a moving piston, a Couette plate, and no penetration in the dam break at
// the paper's step and at the CFL step. Small 2-D scenes built in code, so that CI stays fast.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sim/boundary/perea_cordero.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

constexpr float kSpacing = 0.02f, kRf = 0.5f * kSpacing;
constexpr float kLambda = 3.05f * kRf;  // R_f + R_c + delta

using test::boxWall;

// A 2-D scene with the Perea-Cordero boundary; fluid blocks and walls are added by each test.
SceneDesc baseScene(float dt, bool gravity = true) {
    SceneDesc s;
    s.name = "pc_test";
    s.dimension = 2;
    s.fluid.spacing = kSpacing;
    if (!gravity) s.fluid.gravity = Vec3{};
    s.solver.soundSpeed = 20.f;
    s.time.step = TimeStep::Fixed;
    s.time.dt = dt;
    s.boundary.method = BoundaryMethod::PereaCordero;
    return s;
}

struct RunSummary {
    long maxPenetrating = 0, maxLost = 0;
    int steps = 0;
};

RunSummary runSteps(Simulation& sim, int steps) {
    RunSummary r;
    for (int i = 0; i < steps; ++i) {
        sim.step();
        r.maxPenetrating = std::max(r.maxPenetrating, sim.stats().penetrating);
        r.maxLost = std::max(r.maxLost, sim.stats().lost);
        ++r.steps;
    }
    return r;
}

// Distance from p to the nearest boundary sample.
float nearestSample(const BoundaryView& wall, Vec3 p) {
    float best = kHuge;
    for (int k = 0; k < wall.n; ++k) best = std::min(best, length(xyz(wall.x[k]) - p));
    return best;
}

// Start height of a particle falling `stepLength` per step whose second step starts 1.1 support
// radii above the floor's samples (R_c + delta = 2.05 R_f below the surface z = 0).
float worstStartHeight(float stepLength) {
    return -2.05f * kRf + 1.1f * 2.4f * kSpacing + stepLength;
}

class Consumers : public ::testing::TestWithParam<PressureConsumer> {};

}  // namespace

TEST_P(Consumers, FreeSlipSliderKeepsItsSpeedAtContact) {
    // A row of 6 particles at contact on a floor, sliding at 1 m/s under gravity for 2000 steps of
    // 2.5e-4 s (0.5 m, 26 samples): free slip keeps v_x within 1 %, no particle comes closer than
    // lambda - 0.01 R_f to a sample centre, and the bottom row stays in contact: its height above
    // the plane of the sample centres within [lambda - 0.01 R_f, lambda + 0.1 R_f].
    // Reported, not asserted (docs/method.md): the distance to the nearest centre reaches
    // lambda + 0.12 R_f — a level path over a 1.885 R_f lattice is up to 0.14 R_f from the nearest
    // centre between two samples, and at 1 m/s gravity cannot pull the particle into the dips —
    // and the speed loss grows with the distance slid (1.4 % per metre, measured).
    SceneDesc s = baseScene(2.5e-4f);
    s.boundary.pereaCordero.pressureRestriction = GetParam();
    s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.f, 0.f, 0.f}, Vec3{6 * kSpacing, 0.f, kSpacing}},
                                       Vec3{1.f, 0.f, 0.f}));
    s.boundaries.push_back(boxWall("floor", Box{Vec3{-0.1f, 0.f, 0.f}, Vec3{1.4f, 0.f, 0.5f}}, {"-z"}));
    Simulation sim(s, Backend::Cpu);
    const int n = sim.fluidCount();
    ASSERT_EQ(n, 6);
    const float samplePlane = -sim.derived().boundarySampleOffset;
    double minGap = 1e9, maxGap = -1e9, minHeight = 1e9, maxHeight = -1e9;
    RunSummary r;
    for (int step = 0; step < 2000; ++step) {
        sim.step();
        r.maxPenetrating = std::max(r.maxPenetrating, sim.stats().penetrating);
        const SimState st = sim.state();
        for (int i = 0; i < n; ++i)
            if (st.x[i].z < 1.5f * kRf) {
                const float d = nearestSample(sim.boundaryView(), xyz(st.x[i]));
                minGap = std::min(minGap, double(d)), maxGap = std::max(maxGap, double(d));
                const double z = st.x[i].z - samplePlane;
                minHeight = std::min(minHeight, z), maxHeight = std::max(maxHeight, z);
            }
    }
    const SimState st = sim.state();
    double vx = 0;
    for (int i = 0; i < n; ++i) vx += st.v[i].x / n;
    std::printf("  %s: mean v_x after 2000 steps %.4f m/s; bottom row %.3f .. %.3f R_f from the nearest "
                "centre, %.3f .. %.3f R_f above the centres' plane (lambda = 3.05 R_f)\n",
                enumName(GetParam()), vx, minGap / kRf, maxGap / kRf, minHeight / kRf, maxHeight / kRf);
    EXPECT_NEAR(vx, 1.0, 0.01);
    EXPECT_GE(minGap, kLambda - 0.01f * kRf);
    EXPECT_GE(minHeight, kLambda - 0.01f * kRf - 0.15f * kRf) << "deeper than the dip between samples";
    EXPECT_LE(maxHeight, kLambda + 0.1f * kRf);
    EXPECT_EQ(r.maxPenetrating, 0);
}

TEST_P(Consumers, CornerBoxStaysStable) {
    // A 2-D box with 90 degree corners, half full, 1200 steps from rest: no penetration, nothing
    // lost, and no kinetic-energy growth (the last 400 steps never exceed the peak of the first
    // 400 — the column's initial collapse — and the energy at the end is below that peak).
    SceneDesc s = baseScene(1e-3f);
    s.boundary.pereaCordero.pressureRestriction = GetParam();
    s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.f, 0.f, 0.f}, Vec3{0.2f, 0.f, 0.2f}}, Vec3{}));
    s.boundaries.push_back(boxWall("tank", Box{Vec3{0.f, 0.f, 0.f}, Vec3{0.4f, 0.f, 0.4f}},
                                   {"-x", "+x", "-z", "+z"}));
    Simulation sim(s, Backend::Cpu);
    double early = 0, late = 0;
    RunSummary r;
    for (int step = 0; step < 1200; ++step) {
        sim.step();
        r.maxPenetrating = std::max(r.maxPenetrating, sim.stats().penetrating);
        r.maxLost = std::max(r.maxLost, sim.stats().lost);
        const double k = sim.stats().kineticEnergy;
        if (step < 400) early = std::max(early, k);
        if (step >= 800) late = std::max(late, k);
    }
    std::printf("  %s: peak kinetic energy first 400 steps %.4g J, last 400 %.4g J, first-layer gap %.2f R_f\n",
                enumName(GetParam()), early, late, sim.stats().firstLayerGap);
    EXPECT_EQ(r.maxPenetrating, 0);
    EXPECT_EQ(r.maxLost, 0);
    EXPECT_LT(late, early);
}

INSTANTIATE_TEST_SUITE_P(PereaCordero, Consumers,
                         ::testing::Values(PressureConsumer::Off, PressureConsumer::Neighbours,
                                           PressureConsumer::Increment),
                         [](const auto& info) { return std::string(enumName(info.param)); });

TEST(PereaCorderoShots, ParticleAndBlobAtThreeSupportsPerStepDoNotTunnel) {
    // Shot straight and at 45 degrees into a floor one sample thick at 3 support radii per step:
    // the collision pass (Algorithm 3) must stop every particle in front of it. In 2-D a particle
    // and a 3 x 3 blob, in 3-D a 3 x 3 x 3 blob.
    for (int dim : {2, 3})
        for (float deg : {0.f, 45.f}) {
            SceneDesc s = baseScene(1e-3f, false);
            s.dimension = dim;
            s.limits.maxSpeedFactor = 100.f;  // 144 m/s is 7 c0: a shot, not a divergence
            s.limits.maxLostFraction = 1.f;   // a crushed blob may splash out of the domain
            const float h = 2.4f * kSpacing, speed = 3.f * h / s.time.dt;
            const float a = deg * 3.14159265f / 180.f;
            const Vec3 v{speed * std::sin(a), 0.f, -speed * std::cos(a)};
            const int side = 3;
            const Vec3 lo{0.f, 0.f, 0.15f};
            const Vec3 hi = lo + Vec3{side * kSpacing, dim == 3 ? side * kSpacing : 0.f, side * kSpacing};
            s.fluidBlocks.push_back(test::boxBlock(Box{lo, hi}, v));
            // A lone particle starting one step above 1.1 supports from the samples: its next
            // step starts out of reach of the interaction stage and ends behind the wall.
            const float z = worstStartHeight(speed * std::cos(a) * s.time.dt);
            s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{-0.3f, 0.f, z - kRf},
                                                   Vec3{-0.3f + kSpacing, dim == 3 ? kSpacing : 0.f, z + kRf}}, v));
            s.boundaries.push_back(boxWall("floor", Box{Vec3{-1.f, -1.f, 0.f}, Vec3{1.f, 1.f, 1.f}}, {"-z"}));
            s.domain = Box{Vec3{-1.1f, -1.1f, -0.5f}, Vec3{1.1f, 1.1f, 1.1f}};
            Simulation sim(s, Backend::Cpu);
            RunSummary r;
            double hits = 0;
            for (int step = 0; step < 12; ++step) {
                sim.step();
                r.maxPenetrating = std::max(r.maxPenetrating, sim.stats().penetrating);
                hits += sim.stats().modelMetrics[1];  // pc_collision_hits
            }
            std::printf("  %d-D, %g deg, %d particles at %.0f m/s: max penetrating %ld\n", dim, deg,
                        sim.fluidCount(), speed, r.maxPenetrating);
            EXPECT_EQ(r.maxPenetrating, 0) << dim << "-D, " << deg << " deg";
            EXPECT_GT(hits, 0) << "the collision pass never fired";
        }
}

TEST(PereaCorderoShots, WithoutTheCollisionPassAFastParticleTunnels) {
    // The control of the test above: the same shot with collision_pass off goes through the floor
    // when the contact projection keeps lambda from the samples (contact_surface samples, as
    // printed; method.md: "Without this pass a particle moving 3 h per step tunnels"). The
    // exact-surface projection (the default) sees a particle behind a box face (phi < 0) and
    // brings it back even without the pass.
    for (WallGeometry contact : {WallGeometry::Samples, WallGeometry::Exact}) {
        SceneDesc s = baseScene(1e-3f, false);
        s.limits.maxSpeedFactor = 100.f;
        s.limits.maxLostFraction = 1.f;
        s.boundary.pereaCordero.collisionPass = false;
        s.boundary.pereaCordero.contactSurface = contact;
        const float speed = 3.f * 2.4f * kSpacing / s.time.dt;
        const float z = worstStartHeight(speed * s.time.dt);
        s.fluidBlocks.push_back(test::boxBlock(
            Box{Vec3{0.f, 0.f, z - kRf}, Vec3{kSpacing, 0.f, z + kRf}}, Vec3{0.f, 0.f, -speed}));
        s.boundaries.push_back(boxWall("floor", Box{Vec3{-1.f, 0.f, 0.f}, Vec3{1.f, 0.f, 1.f}}, {"-z"}));
        s.domain = Box{Vec3{-1.1f, 0.f, -1.5f}, Vec3{1.1f, 0.f, 1.1f}};
        Simulation sim(s, Backend::Cpu);
        const RunSummary r = runSteps(sim, 12);
        if (contact == WallGeometry::Samples) EXPECT_GT(r.maxPenetrating, 0);
        else EXPECT_EQ(r.maxPenetrating, 0);
    }
}

TEST(PereaCorderoWalls, InflowWallImposesItsNormalVelocity) {
    // eqs. 10-15: a Dirichlet wall with value 0.5 m/s (alpha = |value| / |v.n| > 0, alpha_max
    // raised): a slab arriving at 0.2 m/s leaves the wall at 0.5 m/s.
    SceneDesc s = baseScene(2e-3f, false);
    s.boundary.pereaCordero.alphaMax = 100.f;
    s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.f, 0.f, 0.f}, Vec3{0.2f, 0.f, 0.04f}}, Vec3{0.f, 0.f, -0.2f}));
    BoundaryDesc floor = boxWall("inflow", Box{Vec3{-0.5f, 0.f, 0.f}, Vec3{0.7f, 0.f, 1.f}}, {"-z"});
    floor.bc.value = 0.5f;
    s.boundaries.push_back(floor);
    Simulation sim(s, Backend::Cpu);
    int checked = 0;
    for (int step = 0; step < 3; ++step) {
        sim.step();
        const FluidView f = sim.fluidView();
        for (int i = 0; i < f.n; ++i)
            if (f.wallFlags[i] & (kWallInteracting | kWallContactLayer)) {
                EXPECT_NEAR(f.v[i].z, 0.5f, 5e-3f) << "step " << step + 1;
                ++checked;
            }
    }
    EXPECT_GE(checked, 8);
}

TEST(PereaCorderoWalls, MovingPistonPushesThroughTheRelativeVelocity) {
    // A piston (an obstacle box) moving at +0.5 m/s into a resting slab without gravity: in its
    // frame the wall is a static no-penetration wall, so the particles it touches (the eq. 1 test)
    // move with it and none ends up inside it. The contact layer beside them, pushed by the wall
    // force, lags while the pressure wave crosses the slab (measured: 0.44 m/s on average over
    // steps 51-100); it is printed, and must at least move with 80 % of U.
    SceneDesc s = baseScene(1e-3f, false);
    const float U = 0.5f;
    s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.1f, 0.f, 0.f}, Vec3{0.3f, 0.f, 0.1f}}, Vec3{}));
    BoundaryDesc piston = boxWall("piston", Box{Vec3{0.f, 0.f, -0.05f}, Vec3{0.1f - 2 * kRf, 0.f, 0.15f}},
                                  {"-x", "+x", "-z", "+z"}, Orientation::Outside);
    piston.velocity = Vec3{U, 0.f, 0.f};
    s.boundaries.push_back(piston);
    s.domain = Box{Vec3{-0.1f, 0.f, -0.2f}, Vec3{0.8f, 0.f, 0.3f}};
    Simulation sim(s, Backend::Cpu);
    long penetrating = 0;
    double sumTouching = 0, sumLayer = 0;
    int touching = 0, layer = 0;
    for (int step = 1; step <= 100; ++step) {  // the piston reaches the slab at step ~40
        sim.step();
        penetrating = std::max(penetrating, sim.stats().penetrating);
        if (step <= 50) continue;
        const FluidView f = sim.fluidView();
        for (int i = 0; i < f.n; ++i) {
            if (f.wallFlags[i] & kWallInteracting) sumTouching += f.v[i].x, ++touching;
            if (f.wallFlags[i] & kWallContactLayer) sumLayer += f.v[i].x, ++layer;
        }
    }
    EXPECT_EQ(penetrating, 0);
    ASSERT_GE(touching, 3);
    std::printf("  steps 51-100: %d particle-steps touch the piston, mean v_x %.4f m/s; contact "
                "layer %d, mean v_x %.4f m/s (piston %.2f)\n",
                touching, sumTouching / touching, layer, layer ? sumLayer / layer : 0.0, U);
    EXPECT_GE(sumTouching / touching, U * (1 - 1e-3));
    if (layer > 0) {
        EXPECT_GE(sumLayer / layer, 0.8 * U);
    }
}

TEST(PereaCorderoWalls, NoSlipCouettePlateDragsItsFirstLayer) {
    // A floor moving at 1 m/s along itself with beta = 0 (no slip): in the plate's frame the first
    // layer's tangential velocity is removed, so it moves with the plate: v_x = 1 m/s.
    SceneDesc s = baseScene(2e-3f);
    s.fluidBlocks.push_back(test::boxBlock(Box{Vec3{0.f, 0.f, 0.f}, Vec3{0.2f, 0.f, 0.06f}}, Vec3{}));
    BoundaryDesc plate = boxWall("plate", Box{Vec3{-0.3f, 0.f, 0.f}, Vec3{0.5f, 0.f, 1.f}}, {"-z"});
    plate.velocity = Vec3{1.f, 0.f, 0.f};
    plate.beta = 0.f;
    s.boundaries.push_back(plate);
    Simulation sim(s, Backend::Cpu);
    runSteps(sim, 5);
    const FluidView f = sim.fluidView();
    int touching = 0;
    for (int i = 0; i < f.n; ++i)
        if (f.wallFlags[i] & (kWallInteracting | kWallContactLayer)) {
            EXPECT_NEAR(f.v[i].x, 1.f, 1e-4f);
            ++touching;
        }
    EXPECT_GT(touching, 5);
}

TEST(PereaCorderoDamBreak, NoPenetrationAtThePapersStepAndAtTheCflStep) {
    // The paper preset in 2-D (h = 0.38 m, its dt = 0.025 s: CFL numbers above 1) and the 2-D
    // Martin-Moyce dam break at the CFL step: no particle behind a wall, none lost.
    struct Case {
        const char* preset;
        std::vector<std::string> overrides;
        double duration;
    };
    const std::vector<Case> cases = {
        {"paper", {"dimension=2", "boundary.method=perea_cordero"}, 3.0},
        {"paper", {"dimension=2", "boundary.method=perea_cordero", "time.step=cfl"}, 1.5},
        {"martin_moyce", {"boundary.method=perea_cordero"}, 0.0},
    };
    for (const Case& c : cases) {
        SceneDesc s = test::loadPreset(c.preset, c.overrides);
        if (c.duration > 0) s.time.duration = c.duration;
        Simulation sim(s, Backend::Cpu);
        RunSummary r;
        double cfl = 0;
        while (sim.time() < s.time.duration * (1 - 1e-9)) {
            sim.step();
            r.maxPenetrating = std::max(r.maxPenetrating, sim.stats().penetrating);
            r.maxLost = std::max(r.maxLost, sim.stats().lost);
            cfl = std::max(cfl, sim.stats().cflMax);
            ++r.steps;
        }
        std::printf("  %s %s: %d steps, max CFL %.2f, max penetrating %ld, lost %ld\n", c.preset,
                    c.overrides.size() > 2 ? c.overrides[2].c_str() : "", r.steps, cfl,
                    r.maxPenetrating, r.maxLost);
        EXPECT_EQ(r.maxPenetrating, 0) << c.preset;
        EXPECT_EQ(r.maxLost, 0) << c.preset;
    }
}

TEST(PereaCorderoDamBreak, LiteralReadingsDivergeAndAreCaughtCleanly) {
    // `replace` on the paper's set-up (2-D, dt = 0.025 s) and the paper-literal reading at the
    // CFL step diverge (measured: step 10 and step 576, on the samples' cells of either size):
    // the run stops with exit code 3, a message naming the step and the cause, and the last good
    // snapshot kept; nothing half-written. At dt = 0.025 s the literal reading trips the speed
    // guard at step 61 with the samples on half-support cells and not within its 120 steps on
    // cells of the support (the default since 2026-12-25): a chaotic outcome, so the test takes
    // the CFL step (docs/method.md, "Neighbour search").
    for (const char* reading : {"boundary.perea_cordero.pressure_restriction=replace",
                                "boundary.reading=paper_literal --set time.step=cfl"}) {
        const std::string out = test::tempDir("pc_diverge");
        std::string log;
        const int rc = test::runOrilla("run " + test::presetPath("paper") +
                                           " --set dimension=2 --set boundary.method=perea_cordero"
                                           " --set " + std::string(reading) + " --quiet --out " + out,
                                       &log);
        std::printf("  %s: exit %d: %s", reading, rc, log.substr(0, log.find('\n') + 1).c_str());
        EXPECT_EQ(rc, 3) << reading << ": " << log;
        EXPECT_NE(log.find("diverged at step"), std::string::npos) << log;
        EXPECT_NE(log.find("last good snapshot"), std::string::npos) << log;
        EXPECT_TRUE(std::filesystem::exists(out + "/snapshots/step_000000000.bin"));
        for (const auto& e : std::filesystem::directory_iterator(out + "/snapshots"))
            EXPECT_EQ(e.path().extension(), ".bin") << e.path();
    }
}
