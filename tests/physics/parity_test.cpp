// CPU/GPU parity (runs where a CUDA device is present; skipped otherwise): from the same state,
// 30 steps on both backends give positions within 1e-3 spacings and densities within 1e-4 rho0;
// whole preset runs (chaotic) agree in aggregates: surge front within 2 %, kinetic energy within
// 5 %, no penetration on either. CUDA runs themselves are bit-reproducible: the radix sort is
// stable and no sum uses float atomics (reductions combine fixed blocks in a fixed order).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "sim/core/backend.h"
#include "sim/probes.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

struct ById {
    std::map<uint32_t, Vec4> x;
    std::map<uint32_t, float> rho;
};

ById byId(const Simulation& sim) {
    const SimState s = sim.state();
    const std::vector<float> rho = sim.density();
    ById out;
    for (size_t i = 0; i < s.id.size(); ++i) {
        out.x[s.id[i]] = s.x[i];
        out.rho[s.id[i]] = rho[i];
    }
    return out;
}

// Every boundary model the parity tests cover (the whole-run test leaves out Oger 2006, whose
// PCISPH dam break diverges at step 217: docs/baselines.md).
const char* const kMethods[] = {"boundary.method=akinci2012", "boundary.method=perea_cordero",
                                "boundary.method=becker2009"};
const char* const kStepMethods[] = {"boundary.method=akinci2012", "boundary.method=perea_cordero",
                                    "boundary.method=oger2006", "boundary.method=becker2009",
                                    "boundary.method=oger2006 boundary.oger2006.planes=samples",
                                    "boundary.method=becker2009 boundary.becker2009.planes=samples"};

// "k=v k=v" as overrides.
std::vector<std::string> splitOverrides(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string kv; in >> kv;) out.push_back(kv);
    return out;
}

// The wall kernels on lanes (sim/core/lanes.h): CUDA's lanes and shuffles add the same terms in
// the same order as the CPU's slots, so with FMA off (the default) the two backends' states are
// the same bits, not only within the tolerances above: the 3-D dam break, 30 steps, each model
// whose wall terms share their walks, at 2, 4 and 32 lanes, with the wall selection and without.
TEST(Parity, WallLanesAddAsTheCpuBitForBit) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* method : {"boundary.method=akinci2012", "boundary.method=perea_cordero", "boundary.method=oger2006"})
    for (const char* lanes : {"search.wall_lanes=2", "search.wall_lanes=4", "search.wall_lanes=32"})
    for (const char* selection : {"search.wall_selection=on", "search.wall_selection=off"}) {
        SCOPED_TRACE(std::string(method) + " " + lanes + " " + selection);
        const SceneDesc scene =
            test::loadPreset("dam_break", {method, lanes, selection, "fluid.spacing=0.02", "solver.eta=0.01"});
        Simulation cpu(scene, Backend::Cpu), gpu(scene, Backend::Cuda);
        for (int i = 0; i < 30; ++i) {
            cpu.step();
            gpu.step();
        }
        const SimState a = cpu.state(), b = gpu.state();
        ASSERT_EQ(a.x.size(), b.x.size());
        EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4)));
        EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4)));
        EXPECT_TRUE(cpu.density() == gpu.density());
    }
}

// The end state's statistics (sim/solver/statistics.cpp) on CUDA: its reductions are combined on
// the device and the first-layer pass reads the minimum distance where the first left it. With the
// states the same bits (above), the maxima, minima and counts are the same and the sums agree to
// their order's rounding, every step.
TEST(Parity, EndStateStatisticsAgree) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* method : {"boundary.method=akinci2012", "boundary.method=perea_cordero", "boundary.method=oger2006"}) {
        SCOPED_TRACE(method);
        const SceneDesc scene = test::loadPreset("dam_break", {method, "fluid.spacing=0.02", "solver.eta=0.01"});
        Simulation cpu(scene, Backend::Cpu), gpu(scene, Backend::Cuda);
        for (int i = 0; i < 30; ++i) {
            cpu.step();
            gpu.step();
            const StepStats &a = cpu.stats(), &b = gpu.stats();
            SCOPED_TRACE("step " + std::to_string(a.step));
            EXPECT_EQ(a.densityErrorMax, b.densityErrorMax);
            EXPECT_EQ(a.densityErrorMaxNearWall, b.densityErrorMaxNearWall);
            EXPECT_EQ(a.densityErrorMaxBulk, b.densityErrorMaxBulk);
            EXPECT_EQ(a.speedMax, b.speedMax);
            EXPECT_EQ(a.penetrating, b.penetrating);
            EXPECT_EQ(a.overlapping, b.overlapping);
            EXPECT_EQ(a.lost, b.lost);
            EXPECT_NEAR(a.kineticEnergy, b.kineticEnergy, 1e-9 * a.kineticEnergy + 1e-30);
            EXPECT_NEAR(a.densityErrorMean, b.densityErrorMean, 1e-9 * a.densityErrorMean + 1e-30);
            EXPECT_GT(a.firstLayerGap, 0.0);
            EXPECT_NEAR(a.firstLayerGap, b.firstLayerGap, 1e-9 * a.firstLayerGap);
        }
    }
}

TEST(Parity, ThirtyStepsFromTheSameState) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* method : kStepMethods)
    for (const char* preset : {"dam_break", "martin_moyce"}) {
        SCOPED_TRACE(std::string(preset) + " " + method);
        std::vector<std::string> o = splitOverrides(method);
        o.push_back(std::string("dam_break") == preset ? "fluid.spacing=0.015" : "solver.eta=0.01");
        const SceneDesc scene = test::loadPreset(preset, o);
        Simulation cpu(scene, Backend::Cpu), gpu(scene, Backend::Cuda);
        for (int i = 0; i < 30; ++i) {
            cpu.step();
            gpu.step();
        }
        const ById a = byId(cpu), b = byId(gpu);
        ASSERT_EQ(a.x.size(), b.x.size());
        double maxDx = 0, maxDrho = 0;
        for (const auto& [id, xa] : a.x) {
            const Vec4 xb = b.x.at(id);
            maxDx = std::max<double>(maxDx, length(xyz(xa) - xyz(xb)));
            maxDrho = std::max<double>(maxDrho, std::fabs(a.rho.at(id) - b.rho.at(id)));
        }
        const double s = scene.fluid.spacing, rho0 = scene.fluid.restDensity;
        std::printf("  %s, %s: max |dx| = %.3e spacings, max |drho| = %.3e rho0\n", preset, method,
                    maxDx / s, maxDrho / rho0);
        EXPECT_LT(maxDx, 1e-3 * s);
        EXPECT_LT(maxDrho, 1e-4 * rho0);
    }
}

// Moving and dynamic bodies (docs/bodies.md): the body presets under every model that moves a
// body, 60 steps from the same state on both backends. The bodies' loads and contacts are summed
// in the same order on both (reduceAlike, sim/core/parallel.h). Summed in each backend's own
// order they differed in the last bits, and on an H200 the floating box under Perea-Cordero
// drifted apart by 2.7e-2 spacings in 60 steps. In the same order the states are bit-identical
// (all twelve cases on an H100, docs/BENCHMARKS.md): the fluid's positions and densities, and
// every body's state.
TEST(Parity, BodiesFromTheSameState) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* method : kMethods)
    for (const char* preset : {"rotating_paddle", "wave_maker", "floating_box", "dam_break_cube"}) {
        SCOPED_TRACE(std::string(preset) + " " + method);
        const SceneDesc scene = test::loadPreset(preset, {method});
        Simulation cpu(scene, Backend::Cpu), gpu(scene, Backend::Cuda);
        for (int i = 0; i < 60; ++i) {
            cpu.step();
            gpu.step();
        }
        const ById a = byId(cpu), b = byId(gpu);
        ASSERT_EQ(a.x.size(), b.x.size());
        double maxDx = 0;
        for (const auto& [id, xa] : a.x) maxDx = std::max<double>(maxDx, length(xyz(xa) - xyz(b.x.at(id))));
        const double s = scene.fluid.spacing;
        double maxBody = 0, maxBodyV = 0;
        int bodiesDiffering = 0;
        for (size_t k = 0; k < scene.boundaries.size(); ++k) {
            const BodyState p = cpu.bodyState(int(k)), q = gpu.bodyState(int(k));
            maxBody = std::max<double>(maxBody, length(p.position - q.position));
            maxBodyV = std::max<double>(maxBodyV, length(p.velocity - q.velocity));
            auto same = [](const auto& u, const auto& w) { return std::memcmp(&u, &w, sizeof(u)) == 0; };
            bodiesDiffering += !(same(p.position, q.position) && same(p.orientation, q.orientation) &&
                                 same(p.velocity, q.velocity) && same(p.angularVelocity, q.angularVelocity));
        }
        std::printf("  %s, %s: max |dx| = %.3e spacings, bodies |dx| = %.3e spacings, |dv| = %.3e m/s\n",
                    preset, method, maxDx / s, maxBody / s, maxBodyV);
        int fluidDiffering = 0;
        for (const auto& [id, xa] : a.x) {
            const Vec4 xb = b.x.at(id);
            const float ra = a.rho.at(id), rb = b.rho.at(id);
            fluidDiffering +=
                std::memcmp(&xa, &xb, sizeof(Vec4)) != 0 || std::memcmp(&ra, &rb, sizeof(float)) != 0;
        }
        EXPECT_EQ(fluidDiffering, 0) << "particles whose position or density differ";
        EXPECT_EQ(bodiesDiffering, 0) << "bodies whose state differs";
        EXPECT_EQ(cpu.stats().penetrating, gpu.stats().penetrating);
    }
}

TEST(Parity, WholeRunAggregates) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* method : kMethods) {
    SCOPED_TRACE(method);
    const SceneDesc scene = test::loadPreset("martin_moyce", {method});
    double front[2] = {0, 0}, kinetic[2] = {0, 0};
    long penetrating[2] = {0, 0};
    for (int b = 0; b < 2; ++b) {
        Simulation sim(scene, b == 0 ? Backend::Cpu : Backend::Cuda);
        const ProbeSet probes(scene);
        while (sim.time() < scene.time.duration) {
            sim.step();
            penetrating[b] = std::max(penetrating[b], sim.stats().penetrating);
        }
        front[b] = probes.sample(sim)[0];
        kinetic[b] = sim.stats().kineticEnergy;
    }
    std::printf("  %s: front cpu %.4f gpu %.4f; kinetic energy cpu %.4f gpu %.4f\n", method,
                front[0], front[1], kinetic[0], kinetic[1]);
    EXPECT_NEAR(front[1] / front[0], 1.0, 0.02);
    EXPECT_NEAR(kinetic[1] / kinetic[0], 1.0, 0.05);
    EXPECT_EQ(penetrating[0], 0);
    EXPECT_EQ(penetrating[1], 0);
    }
}

TEST(Parity, CudaRunsAreBitReproducible) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.02"});
    Simulation a(scene, Backend::Cuda), b(scene, Backend::Cuda);
    for (int i = 0; i < 40; ++i) {
        a.step();
        b.step();
    }
    const SimState sa = a.state(), sb = b.state();
    EXPECT_EQ(0, std::memcmp(sa.x.data(), sb.x.data(), sa.x.size() * sizeof(Vec4)));
    EXPECT_EQ(sa.id, sb.id);
}

}  // namespace
