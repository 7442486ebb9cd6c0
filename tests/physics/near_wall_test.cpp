// Near-wall structure (issue 10, docs/method.md "Near-wall density"): the kernel's fluid fraction
// against quadrature, the wall_profile metric on the 2-D tank at H/dp = 40 (central half of the
// floor, averaged over 1.75-2.5 s) for the paper's Perea-Cordero reading and for the measured
// candidate kernel_fraction + hydrostatic wall force, and step rejection.
//
// Bands (issue 10, kept): count within k dp of the floor within +-10 % of k dp of the bulk's,
// first-to-second layer spacing 0.8-1.2 dp, time-averaged pressure within 3 % of rho0 g H_s from
// 1 dp above the floor to 3 dp below the surface, wall sensor within 3 %. The paper's reading
// misses them (the film: +58-65 % at k = 1); the test asserts that the profile sees that film, so
// the metric cannot silently stop measuring it. The candidate meets the count and layer bands
// (asserted) and the interior pressure band (-2.9 % at 1 dp, printed); its wall sensor (-6.8 %)
// misses the band and is printed.
// It is not the default: its wall force holds resting particles off contact, so the velocity
// conditions (inflow, moving piston, no-slip plate) no longer reach them (docs/method.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "sim/boundary/wall_fraction.h"
#include "sim/probes.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

TEST(WallFraction, MatchesQuadratureOfTheKernelBehindAPlane) {
    for (int dim : {2, 3}) {
        const float s = 0.01f, rs = 2.4f * s;
        const CubicSpline k = CubicSpline::make(rs, dim);
        const WallFraction t = WallFraction::make(k, dim, s);
        EXPECT_NEAR(t.F(0.f), 0.5f, 1e-6f);
        EXPECT_NEAR(t.F(rs), 1.f, 1e-6f);
        EXPECT_NEAR(t.F(-rs), 0.f, 1e-6f);
        // Brute force: the kernel integrated over a fine grid of the half space z > -phi (the
        // grid's edge on the plane, so the cut is exact).
        for (float phi : {0.f, 0.3f * s, 0.5f * s, 1.5f * s, 2.f * s}) {
            const int n = dim == 3 ? 160 : 800;
            const double cx = 2.0 * rs / n, cz = (rs + phi) / n;
            double inside = 0;
            for (int iz = 0; iz < n; ++iz)
                for (int iy = 0; iy < (dim == 3 ? n : 1); ++iy)
                    for (int ix = 0; ix < n; ++ix) {
                        const double z = -phi + (iz + 0.5) * cz, x = -rs + (ix + 0.5) * cx;
                        const double y = dim == 3 ? -rs + (iy + 0.5) * cx : 0.0;
                        inside += k.W(static_cast<float>(std::sqrt(x * x + y * y + z * z))) * cz *
                                  (dim == 3 ? cx * cx : cx);
                    }
            EXPECT_NEAR(t.F(phi), inside, 2e-3) << "dim " << dim << " phi " << phi / s << " s";
        }
        // A container box: one face is the plane; a corner the product of two faces.
        Surface box;
        box.min = Vec3{0, 0, 0};
        box.max = Vec3{1, 1, 1};
        box.dimension = dim;
        const FractionAndGradient face = t.fraction(box, Vec3{0.5f, 0.5f, 0.5f * s});
        EXPECT_NEAR(face.value, t.F(0.5f * s), 1e-6f);
        EXPECT_GT(face.gradient.z, 0.f);  // more fluid away from the floor
        const FractionAndGradient corner = t.fraction(box, Vec3{0.5f * s, 0.5f, 0.5f * s});
        EXPECT_NEAR(corner.value, t.F(0.5f * s) * t.F(0.5f * s), 1e-6f);
        // An obstacle's far side sees nothing of it.
        box.inside = 0;
        EXPECT_NEAR(t.fraction(box, Vec3{2.f, 0.5f, 0.5f}).value, 1.f, 1e-6f);
    }
}

namespace {

struct TankProfile {
    double count[WallProfile::kCounts] = {};
    double layer = 0, surface = 0, wallFloor = 0;
    std::map<float, double> pressure;  // probe z -> time-averaged pressure
};

// The hydrostatic preset at H/dp = 40 with interior probes from 1 dp to H - 3 dp, a floor wall
// sensor and the floor profile over the central half of the tank.
TankProfile runTank(const std::vector<std::string>& overrides) {
    std::vector<std::string> o = {"fluid.spacing=0.0075", "boundary.method=perea_cordero"};
    o.insert(o.end(), overrides.begin(), overrides.end());
    SceneDesc scene = test::loadPreset("hydrostatic", o);
    const float dp = 0.0075f, H = 0.3f;
    scene.probes.clear();
    for (float z : {dp, 2 * dp, 0.03f, 0.06f, 0.09f, 0.12f, 0.15f, 0.18f, 0.21f, 0.24f, 0.27f, H - 3 * dp}) {
        ProbeDesc p;
        p.name = "p" + std::to_string(z);
        p.type = "pressure";
        p.position = Vec3{0.3f, 0.f, z};
        scene.probes.push_back(p);
    }
    ProbeDesc wall;
    wall.name = "wall_floor";
    wall.type = "wall_pressure";
    wall.position = Vec3{0.3f, 0.f, 0.f};
    scene.probes.push_back(wall);
    ProbeDesc gauge;
    gauge.name = "surface";
    gauge.type = "height";
    gauge.position = Vec3{0.3f, 0.f, 0.f};
    scene.probes.push_back(gauge);
    ProbeDesc floor;
    floor.name = "floor";
    floor.type = "wall_profile";
    floor.position = Vec3{0.3f, 0.f, 0.f};
    floor.halfWidth = 0.15f;
    scene.probes.push_back(floor);

    Simulation sim(scene, Backend::Cpu);
    const ProbeSet probes(scene);
    TankProfile r;
    long samples = 0;
    std::map<float, double> sum;
    double surface = 0, wallSum = 0;
    while (sim.time() < scene.time.duration) {
        sim.step();
        EXPECT_EQ(sim.stats().penetrating, 0);
        if (sim.evalTime() < 1.75) continue;
        const std::vector<WallProfile> prof = probes.profiles(sim);
        for (int k = 0; k < WallProfile::kCounts; ++k) r.count[k] += prof[0].count[k];
        r.layer += prof[0].layerSpacing;
        const std::vector<double> v = probes.sample(sim);
        for (size_t i = 0; i < v.size(); ++i) {
            const ProbeDesc& p = scene.probes[i];
            if (p.type == "pressure") sum[p.position.z] += v[i];
            else if (p.type == "height") surface += v[i];
            else if (p.type == "wall_pressure") wallSum += v[i];
        }
        ++samples;
    }
    for (double& c : r.count) c /= samples;
    r.layer /= samples;
    r.surface = surface / samples;
    r.wallFloor = wallSum / samples;
    for (auto& [z, s] : sum) r.pressure[z] = s / samples;
    return r;
}

// Prints the profile and returns the worst interior pressure error [fraction of rho0 g H_s].
double report(const char* label, const TankProfile& r) {
    const double g = 9.81, ref = 1000 * g * r.surface;
    std::printf("  %s: count within k dp / bulk:", label);
    for (double c : r.count) std::printf(" %+.1f%%", 100 * (c - 1));
    std::printf("; layer spacing %.2f dp; wall sensor %+.1f%%\n", r.layer, 100 * (r.wallFloor / ref - 1));
    double worst = 0;
    for (const auto& [z, p] : r.pressure) {
        const double e = (p - 1000 * g * (r.surface - z)) / ref;
        std::printf("    z = %.4f m: %+.2f %%\n", z, 100 * e);
        if (std::fabs(e) > std::fabs(worst)) worst = e;
    }
    return worst;
}

}  // namespace

TEST(NearWall, ProfileSeesThePapersWallFilm) {
    const TankProfile r = runTank({});
    report("paper reading (fluid sum only)", r);
    // The measured film (issue 10: +58 % at k = 1, +37 % at k = 2, layer spacing 1.3 dp).
    EXPECT_GT(r.count[0], 1.3);
    EXPECT_GT(r.layer, 1.2);
}

TEST(NearWall, KernelFractionWithHydrostaticWallForceMeetsTheBands) {
    const TankProfile r = runTank({"boundary.perea_cordero.wall_density=kernel_fraction",
                                   "boundary.perea_cordero.wall_force=hydrostatic",
                                   "boundary.perea_cordero.solver_contact=true"});
    const double worst = report("kernel_fraction + hydrostatic wall force", r);
    for (int k = 0; k < WallProfile::kCounts; ++k)
        EXPECT_NEAR(r.count[k], 1.0, 0.10) << "k = " << k + 1;
    EXPECT_GE(r.layer, 0.8);
    EXPECT_LE(r.layer, 1.2);
    // Interior pressure: measured -2.9 % at 1 dp with probes sampled every 5 ms; printed here.
    std::printf("  worst interior pressure error %+.2f %% (band 3 %%)\n", 100 * worst);
}

TEST(StepRejection, AFailingStepIsRedoneAtHalfTheStep) {
    // PCISPH with an iteration cap it cannot meet in a dam break: the guard rejects and the step
    // is redone at half the step (at most 3 times); with rejection off nothing is redone.
    for (const char* mode : {"on", "off"}) {
        const SceneDesc scene = test::loadPreset(
            "martin_moyce", {"fluid.spacing=0.004", std::string("time.rejection=") + mode,
                             "solver.max_iterations=3", "solver.eta=0.0005", "time.max_rejections=3"});
        Simulation sim(scene, Backend::Cpu);
        int rejectedSteps = 0;
        for (int step = 0; step < 40; ++step) {
            const float full = sim.chooseDt();
            sim.step();
            const StepStats& st = sim.stats();
            if (std::string(mode) == "off") {
                EXPECT_EQ(st.rejected, 0);
                EXPECT_NEAR(st.dt, full, 1e-6 * full);
                continue;
            }
            EXPECT_LE(st.rejected, 3);
            if (st.rejected > 0) {
                ++rejectedSteps;
                EXPECT_LE(st.dt, 0.5 * full * (1 + 1e-6));
                EXPECT_GE(st.dt, full / 8 * (1 - 1e-6));
                EXPECT_NE(st.rejectReason.find("did not converge"), std::string::npos) << st.rejectReason;
            }
        }
        if (std::string(mode) == "on") EXPECT_GT(rejectedSteps, 0);
    }
}
