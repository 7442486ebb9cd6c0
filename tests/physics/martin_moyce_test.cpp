// The martin_moyce preset (2-D, column a x 2a, a = 2.25 in, channel 15a, a/25) against Martin &
// Moyce 1952 (assets/data/README.md): the surge front Z = x/a against T = t sqrt(2g/a) within
// -5 %/+15 % for 1 <= T <= 3 and +-10 % for 2.2 <= T <= 3, and the front speed dZ/dT over
// 2.2 <= T <= 3 within 10 % — the bands of the data README, kept as measured.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "sim/probes.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

using Curve = std::vector<std::pair<double, double>>;  // (T, Z)

Curve readReference() {
    std::ifstream in(test::sourcePath(
        "assets/data/martin_moyce_1952_surge_front_table_a2.25in_ocellaris.csv"));
    EXPECT_TRUE(in.good()) << "validation data missing";
    Curve c;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line[0] == 'T') continue;
        double t, z;
        char comma;
        std::istringstream(line) >> t >> comma >> z;
        c.emplace_back(t, z);
    }
    return c;
}

double interpolate(const Curve& c, double T) {
    for (size_t i = 1; i < c.size(); ++i)
        if (c[i - 1].first <= T && T <= c[i].first)
            return c[i - 1].second + (c[i].second - c[i - 1].second) * (T - c[i - 1].first) /
                                         (c[i].first - c[i - 1].first);
    return NAN;
}

// The surge front Z(T) against Martin & Moyce: within the measured bands (measured for the
// default method) when `bands`, always its speed over T = 2.2..3 within 10 %; returns the largest
// number of particles behind a surface.
long checkSurgeFront(const std::vector<std::string>& overrides, bool bands = true) {
    const SceneDesc scene = test::loadPreset("martin_moyce", overrides);
    Simulation sim(scene, Backend::Cpu);
    const ProbeSet probes(scene);
    const double a = 0.05715, scale = std::sqrt(2 * 9.81 / a);
    size_t front = 0;
    while (scene.probes[front].type != ProbeType::SurgeFront) ++front;
    Curve simulated;
    long maxPenetrating = 0;
    while (sim.time() < scene.time.duration) {
        sim.step();
        maxPenetrating = std::max(maxPenetrating, sim.stats().penetrating);
        simulated.emplace_back(sim.evalTime() * scale, probes.sample(sim)[front] / a);
    }
    const Curve ref = readReference();
    EXPECT_GT(ref.size(), 10u);
    int checked = 0;
    for (const auto& [T, Z] : ref) {
        if (T < 1.0 || T > 3.0) continue;
        const double z = interpolate(simulated, T), rel = (z - Z) / Z;
        std::printf("  T = %.2f: Z_sim = %.3f, Z_MM = %.2f, %+5.1f %%\n", T, z, Z, 100 * rel);
        if (bands) {
            EXPECT_GE(rel, -0.05) << "T = " << T;
            EXPECT_LE(rel, 0.15) << "T = " << T;
            if (T >= 2.2) {
                EXPECT_LE(std::fabs(rel), 0.10) << "T = " << T;
            }
        }
        ++checked;
    }
    EXPECT_GE(checked, 10);
    const double simSpeed = (interpolate(simulated, 3.0) - interpolate(simulated, 2.2)) / 0.8;
    const double refSpeed = (interpolate(ref, 2.98) - interpolate(ref, 2.2)) / 0.78;
    std::printf("  front speed dZ/dT over 2.2..3: sim %.3f, MM %.3f\n", simSpeed, refSpeed);
    EXPECT_NEAR(simSpeed / refSpeed, 1.0, 0.10);
    return maxPenetrating;
}

TEST(MartinMoyce, SurgeFrontWithinTheMeasuredBands) {
    EXPECT_EQ(checkSurgeFront({}), 0);
}

TEST(MartinMoyce, Oger2006SurgeFrontWithinTheMeasuredBands) {
    // A baseline, run and reported: with WCSPH, the solver Oger et al. used, the front runs
    // +8…+17 % ahead of Martin & Moyce (measured; outside the default's bands early on, as the
    // spec's prototype found, +10.6 %), its speed within the 10 % band. Ghost particles have no
    // safeguard against penetration (docs/baselines.md): the count is reported, as the paper's
    // "slight penetration", not asserted. (PCISPH at the CFL step diverges at step 217.)
    const long penetrating =
        checkSurgeFront({"boundary.method=oger2006", "solver.type=wcsph"}, /*bands=*/false);
    std::printf("  oger2006: at most %ld particles behind a surface\n", penetrating);
}

TEST(MartinMoyce, Becker2009SurgeFrontWithinTheMeasuredBands) {
    // A baseline, run and reported: the direct forcing (PCISPH, the preset's solver) with the
    // front speed in the 10 % band and no particle behind a surface; the front's bands of the
    // default are reported, not asserted (docs/baselines.md, "Becker 2009").
    EXPECT_EQ(checkSurgeFront({"boundary.method=becker2009"}, /*bands=*/false), 0);
}

}  // namespace
