// Reproducibility on the CPU backend: the same scene and build give bit-identical state whatever
// the thread count (fixed-chunk reductions, a stable counting sort, per-particle sums in a fixed
// order), and a run resumed from a snapshot continues bit-identically. Compared through the
// binary's own snapshots, byte for byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/core/error.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "sim/state_io.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

const char* kSmallDamBreak = "--set fluid.spacing=0.04 --quiet";

std::string runSnapshot(const std::string& name, const std::string& extra, const std::string& env,
                        long steps) {
    const std::string out = test::tempDir(name);
    std::string log;
    const int rc = test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak +
                                       " --steps " + std::to_string(steps) + " --out " + out + " " + extra,
                                   &log, env);
    EXPECT_EQ(rc, 0) << log;
    char name9[32];
    std::snprintf(name9, sizeof(name9), "step_%09ld.bin", steps);
    return out + "/snapshots/" + name9;
}

TEST(Determinism, BitIdenticalAtAnyThreadCount) {
    const std::string one = runSnapshot("threads1", "", "ORILLA_THREADS=1", 40);
    const std::string two = runSnapshot("threads2", "", "ORILLA_THREADS=2", 40);
    const std::string three = runSnapshot("threads3", "", "ORILLA_THREADS=3", 40);
    const std::string a = test::readText(one);
    ASSERT_GT(a.size(), 1000u);
    EXPECT_EQ(a, test::readText(two));
    EXPECT_EQ(a, test::readText(three));
    const SimState s = readSnapshot(one);
    EXPECT_EQ(s.step, 40);
    EXPECT_GT(s.time, 0.0);
}

TEST(Determinism, PereaCorderoBitIdenticalAtAnyThreadCountAndAcrossResume) {
    // With the consumers that carry the wall fields into the next step (P' neighbours, rho'
    // carry): the snapshot holds them, so a resumed run continues bit-identically too.
    const std::string pc = "--set boundary.method=perea_cordero"
                           " --set boundary.perea_cordero.pressure_restriction=neighbours"
                           " --set boundary.perea_cordero.density_restriction=carry";
    const std::string one = runSnapshot("pc_threads1", pc, "ORILLA_THREADS=1", 30);
    const std::string three = runSnapshot("pc_threads3", pc, "ORILLA_THREADS=3", 30);
    EXPECT_EQ(test::readText(one), test::readText(three));
    EXPECT_FALSE(readSnapshot(one).pWall.empty());
    const std::string out = test::tempDir("pc_resumed");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak + " " +
                                  pc + " --steps 18 --out " + out, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak + " " +
                                  pc + " --steps 30 --resume " + out, &log), 0) << log;
    EXPECT_EQ(test::readText(one), test::readText(out + "/snapshots/step_000000030.bin"));
}

TEST(Determinism, Oger2006BitIdenticalAtAnyThreadCount) {
    // The ghosts are built inside each particle's own neighbour loop, in the grid's fixed order.
    const std::string og = "--set boundary.method=oger2006";
    const std::string one = runSnapshot("og_threads1", og, "ORILLA_THREADS=1", 30);
    const std::string three = runSnapshot("og_threads3", og, "ORILLA_THREADS=3", 30);
    const std::string a = test::readText(one);
    ASSERT_GT(a.size(), 1000u);
    EXPECT_EQ(a, test::readText(three));
}

TEST(Determinism, Becker2009BitIdenticalAtAnyThreadCount) {
    // The direct forcing touches each particle alone; its force sum is a fixed-order reduction.
    const std::string bk = "--set boundary.method=becker2009";
    const std::string one = runSnapshot("bk_threads1", bk, "ORILLA_THREADS=1", 30);
    const std::string three = runSnapshot("bk_threads3", bk, "ORILLA_THREADS=3", 30);
    const std::string a = test::readText(one);
    ASSERT_GT(a.size(), 1000u);
    EXPECT_EQ(a, test::readText(three));
}

TEST(Determinism, ResumedRunContinuesBitIdentically) {
    const std::string straight = runSnapshot("straight", "", "", 40);
    const std::string out = test::tempDir("resumed");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak +
                                  " --steps 25 --out " + out, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak +
                                  " --steps 40 --resume " + out, &log), 0) << log;
    EXPECT_EQ(test::readText(straight), test::readText(out + "/snapshots/step_000000040.bin"));
    // metrics.csv continues: one row per step, 1..40, no duplicates.
    const std::string metrics = test::readText(out + "/metrics.csv");
    size_t rows = 0;
    for (char c : metrics) rows += c == '\n';
    EXPECT_EQ(rows, 41u);  // header + 40 steps
    // The step, time and physics columns equal the uninterrupted run's (ms_step differs).
    const std::string other = test::readText(
        std::filesystem::path(straight).parent_path().parent_path().string() + "/metrics.csv");
    auto withoutTiming = [](const std::string& csv) {
        std::string out, line;
        std::istringstream in(csv);
        while (std::getline(in, line)) {
            // drop the 4th column (ms_step)
            size_t a = 0;
            for (int k = 0; k < 3; ++k) a = line.find(',', a) + 1;
            const size_t b = line.find(',', a);
            out += line.substr(0, a) + line.substr(b + 1) + "\n";
        }
        return out;
    };
    EXPECT_EQ(withoutTiming(metrics), withoutTiming(other));
}

// The neighbour list (search.neighbour_list) replays the density pass's walk: the same j in the
// same order, so the state is bit-identical to walking the grid in every pass. With the headroom
// at 1 the compressed particles overflow their slots and walk: both paths in one run.
void expectListMatchesWalk(std::vector<std::string> overrides, int steps, bool expectOverflow,
                           Backend backend = Backend::Cpu, const char* preset = "dam_break") {
    if (std::string(preset) == "dam_break") overrides.push_back("fluid.spacing=0.04");
    // The predicted density's own sum differs from the walk's with the list (the next test).
    overrides.push_back("search.list_predicted_density=off");
    auto with = [&](const std::string& list) {
        std::vector<std::string> o = overrides;
        o.push_back("search.neighbour_list=" + list);
        return test::loadPreset(preset, o);
    };
    Simulation walked(with("off"), backend), listed(with("on"), backend);
    ASSERT_EQ(walked.neighbourListCapacity(), 0);
    ASSERT_GT(listed.neighbourListCapacity(), 0);
    // The ghost models' wall kernels read the ghost list (ghost_fluid.h) where the list is on.
    const BoundaryMethod method = listed.scene().boundary.method;
    const bool ghosts = method == BoundaryMethod::Oger2006 || method == BoundaryMethod::PereaCordero;
    int overflow = 0, ghostOverflow = 0;
    for (int i = 0; i < steps; ++i) {
        walked.step();
        listed.step();
        overflow = std::max(overflow, listed.neighbourListOverflow());
        ghostOverflow = std::max(ghostOverflow, listed.ghostListOverflow());
    }
    EXPECT_EQ(walked.ghostListSlots(), 0);
    EXPECT_EQ(listed.ghostListSlots() > 0, ghosts) << preset;
    if (ghosts && expectOverflow) EXPECT_GT(ghostOverflow, 0) << "no lane's ghosts overflowed: the walk not exercised";
    const SimState a = walked.state(), b = listed.state();
    ASSERT_EQ(a.x.size(), b.x.size());
    EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(a.p.data(), b.p.data(), a.p.size() * sizeof(float)));
    EXPECT_EQ(a.time, b.time);
    if (expectOverflow)
        EXPECT_GT(overflow, 0) << "the walk fallback was not exercised";
    else
        EXPECT_EQ(overflow, 0);
}

TEST(NeighbourList, BitIdenticalToTheWalk) { expectListMatchesWalk({}, 40, false); }

TEST(NeighbourList, BitIdenticalToTheWalkWithOverflowXsphAndPereaCordero) {
    expectListMatchesWalk({"search.list_headroom=1", "fluid.viscosity=xsph", "boundary.method=perea_cordero"},
                          30, true);
}

// The ghost models' wall kernels with the list read the ghosts the density pass recorded
// (ghost_fluid.h, GhostListView): the same state as walking, around meshes and obstacle boxes
// (the general form's tangent planes and solid test), with a moving tank and with Oger's
// viscosity ghosts, where lanes' ghosts fit and where they overflow.
TEST(NeighbourList, GhostListBitIdenticalToTheWalk) {
    for (const char* method : {"perea_cordero", "oger2006"}) {
        const std::string m = std::string("boundary.method=") + method;
        // 8 lanes: a few ghosts a lane, so that some overflow and walk.
        expectListMatchesWalk({m, "search.list_headroom=1", "search.wall_lanes=8", "boundary.oger2006.alpha=0.05"},
                              15, true, Backend::Cpu, "mesh_obstacles");
        expectListMatchesWalk({m, "boundaries.0.velocity=[0.2,0,0]"}, 30, false);
    }
}

// Without the stored gradient factors (search.list_gradients=off) the passes compute them: the
// same state.
TEST(NeighbourList, BitIdenticalToTheWalkWithoutStoredGradients) {
    expectListMatchesWalk(
        {"search.list_gradients=off", "search.list_headroom=1", "boundary.method=perea_cordero"}, 30, true);
    // auto: on the CPU always, on CUDA up to kStoredGradientSlots slots (36 at support 2, 75 at 2.4).
    for (int slots : {36, 75}) {
        EXPECT_TRUE(storesListGradients(AutoOnOff::Auto, Backend::Cpu, slots));
        EXPECT_TRUE(storesListGradients(AutoOnOff::On, Backend::Cuda, slots));
        EXPECT_FALSE(storesListGradients(AutoOnOff::Off, Backend::Cpu, slots));
    }
    EXPECT_TRUE(storesListGradients(AutoOnOff::Auto, Backend::Cuda, 36));
    EXPECT_FALSE(storesListGradients(AutoOnOff::Auto, Backend::Cuda, 75));
}

// search.list_predicted_density: PCISPH's predicted density over the list's pairs, distances at
// the prediction. It drops only the pairs that enter the support within the step, whose kernel is
// near its edge (W ~ (1 - q)^3): one step from a state of the running dam break (the wave moving
// along the floor) differs from the walk's, but by far less than the solve's tolerance.
TEST(NeighbourList, PredictedDensityFromTheListDropsOnlyTheEnteringPairs) {
    const std::vector<std::string> base = {"fluid.spacing=0.04", "search.neighbour_list=on",
                                           "search.list_headroom=1", "search.list_predicted_density=off"};
    std::vector<std::string> listed = base;
    listed.push_back("search.list_predicted_density=on");
    const SceneDesc walkScene = test::loadPreset("dam_break", base);
    Simulation running(walkScene, Backend::Cpu);
    for (int i = 0; i < 60; ++i) running.step();
    const SimState start = running.state();
    Simulation walk(walkScene, Backend::Cpu), list(test::loadPreset("dam_break", listed), Backend::Cpu);
    walk.setState(start);
    list.setState(start);
    walk.step();
    list.step();
    EXPECT_GT(list.neighbourListOverflow(), 0) << "the walk fallback was not exercised";
    const SimState a = walk.state(), b = list.state();
    ASSERT_EQ(a.x.size(), b.x.size());
    const float spacing = walkScene.fluid.spacing;
    float maxDx = 0, maxDp = 0, maxP = 0;
    for (size_t i = 0; i < a.x.size(); ++i) {
        maxDx = std::max(maxDx, length(xyz(a.x[i]) - xyz(b.x[i])));
        maxDp = std::max(maxDp, std::abs(a.p[i] - b.p[i]));
        maxP = std::max(maxP, a.p[i]);
    }
    std::printf("list predicted density, one step: max |dx| = %.3g spacing, max |dp| = %.3g of max p\n",
                maxDx / spacing, maxDp / maxP);
    EXPECT_GT(maxDp, 0.f) << "no pair entered the support: the switch is not exercised";
    EXPECT_LT(maxDx, 5e-5f * spacing);  // 10x the 5.4e-6 measured
    EXPECT_LT(maxDp, 2.5e-3f * maxP);   // 10x the 2.6e-4 measured
    // auto: the list while the fastest particle moves at most half a smoothing length in the step.
    const float h = 0.01f;
    EXPECT_TRUE(usesListPredictedDensity(AutoOnOff::Auto, 0.4f * h, h));  // a CFL step at time.cfl 0.4
    EXPECT_FALSE(usesListPredictedDensity(AutoOnOff::Auto, 0.6f * h, h));
    EXPECT_TRUE(usesListPredictedDensity(AutoOnOff::On, 9.f * h, h));
    EXPECT_FALSE(usesListPredictedDensity(AutoOnOff::Off, 0.f, h));
}

TEST(NeighbourList, AutoWithinTheBackendsBudget) {
    const size_t cpu = neighbourListBudget(Backend::Cpu), gib = size_t(1) << 30;
    EXPECT_EQ(cpu, 2 * gib);
    EXPECT_TRUE(wantsNeighbourList(AutoOnOff::Auto, 100000, 36, cpu, "s.json"));
    EXPECT_FALSE(wantsNeighbourList(AutoOnOff::Off, 100000, 36, cpu, "s.json"));
    EXPECT_TRUE(wantsNeighbourList(AutoOnOff::On, 100000, 36, 0, "s.json"));
    // 4M particles at support 2.4 (75 slots): 2.4 GB, so auto walks on the CPU; `on` still takes
    // it, and a card of 80 GB (a budget of 20) takes it under auto.
    EXPECT_FALSE(wantsNeighbourList(AutoOnOff::Auto, 4000000, 75, cpu, "s.json"));
    EXPECT_TRUE(wantsNeighbourList(AutoOnOff::On, 4000000, 75, cpu, "s.json"));
    EXPECT_TRUE(wantsNeighbourList(AutoOnOff::Auto, 4000000, 75, 20 * gib, "s.json"));
    if (!cudaAvailable()) {
        EXPECT_EQ(neighbourListBudget(Backend::Cuda), 0u);
    }
    // Beyond the 32-bit index: auto walks, `on` is an error naming the file and the parameter.
    EXPECT_FALSE(wantsNeighbourList(AutoOnOff::Auto, 40000000, 75, 64 * gib, "s.json"));
    try {
        wantsNeighbourList(AutoOnOff::On, 40000000, 75, cpu, "s.json");
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("s.json: search.neighbour_list"), std::string::npos) << e.what();
    }
}

TEST(NeighbourList, BitIdenticalToTheWalkOnCuda) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    for (const char* gradients : {"search.list_gradients=on", "search.list_gradients=off"})
        expectListMatchesWalk({gradients, "search.list_headroom=1", "boundary.method=perea_cordero",
                               "search.wall_selection=on"},  // the ghost list's rows
                              30, true, Backend::Cuda);
}

// The wall kernels at the evaluation positions run over the particles that have a wall term there
// (Terms::wallFreeAtEval, IndexSelection): the same state bit for bit as running them over every
// particle, for each model (with Oger's fitted planes and Akinci's friction, whose terms have
// walks of their own), and the selection leaves out the particles away from the walls. On CUDA
// the first step selects more particles than IndexSelection::kFirstRoom, so its passes walk
// the selection's bits (the overflow path) and the later ones its grown buffer.
void expectWallSelectionMatchesAll(Backend backend, const char* spacing = "fluid.spacing=0.04") {
    for (const char* method : {"akinci2012", "perea_cordero", "oger2006", "becker2009"}) {
        std::vector<std::string> o = {spacing, std::string("boundary.method=") + method,
                                      "boundary.oger2006.planes=samples",
                                      "boundary.akinci2012.viscosity=0.05"};
        std::vector<std::string> on = o, off = o;
        on.push_back("search.wall_selection=on");
        off.push_back("search.wall_selection=off");
        Simulation selected(test::loadPreset("dam_break", on), backend),
            all(test::loadPreset("dam_break", off), backend);
        int fewest = selected.fluidCount(), most = 0, first = 0;
        for (int i = 0; i < 30; ++i) {
            selected.step();
            all.step();
            fewest = std::min(fewest, selected.wallParticleCount());
            most = std::max(most, selected.wallParticleCount());
            if (i == 0) first = selected.wallParticleCount();
        }
        if (backend == Backend::Cuda) {
            EXPECT_GT(first, IndexSelection::kFirstRoom) << method;
        }
        EXPECT_EQ(all.wallParticleCount(), 0) << method;
        EXPECT_GT(fewest, 0) << method;
        EXPECT_LT(most, selected.fluidCount() * 3 / 4) << method;  // a coarse tank: most are near a wall
        const SimState a = selected.state(), b = all.state();
        ASSERT_EQ(a.x.size(), b.x.size());
        EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4))) << method;
        EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4))) << method;
        EXPECT_EQ(0, std::memcmp(a.p.data(), b.p.data(), a.p.size() * sizeof(float))) << method;
        EXPECT_EQ(selected.density(), all.density()) << method;
        // The model's counts too: Perea-Cordero's restriction runs over a selection of its own
        // (the particles its walks reach), and its flags are counted into these.
        EXPECT_EQ(selected.stats().modelMetrics, all.stats().modelMetrics) << method;
        if (std::string(method) == "perea_cordero") {
            ASSERT_FALSE(all.stats().modelMetrics.empty());
            EXPECT_GT(all.stats().modelMetrics[0], 0) << "particles restricted (pc_interacting)";
        }
    }
}

// search.wall_lanes = auto: 4 lanes up to 2M fluid particles, 1 beyond, whatever the backend
// (a CPU run and a CUDA run of a scene must add the same terms in the same order); a set value
// is kept.
TEST(WallLanes, AutoByTheParticleCountAndTheModel) {
    for (bool ghostWalks : {false, true}) {
        const int lanes = ghostWalks ? 2 : 4;
        EXPECT_EQ(resolvedWallLanes(0, 1000, ghostWalks), lanes);
        EXPECT_EQ(resolvedWallLanes(0, 1062882, ghostWalks), lanes);
        EXPECT_EQ(resolvedWallLanes(0, kWallLanesUpTo, ghostWalks), lanes);
        EXPECT_EQ(resolvedWallLanes(0, kWallLanesUpTo + 1, ghostWalks), 1);
        EXPECT_EQ(resolvedWallLanes(0, 4194304, ghostWalks), 1);
        EXPECT_EQ(resolvedWallLanes(8, 4194304, ghostWalks), 8);
        EXPECT_EQ(resolvedWallLanes(1, 1000, ghostWalks), 1);
    }
    // The ghost models take 2 with the list or without (so the list keeps the walk's sums);
    // Akinci and Perea-Cordero's fraction readings 4.
    auto lanes = [](const char* method, const char* list) {
        const SceneDesc scene = test::loadPreset(
            "dam_break", {std::string("boundary.method=") + method, "fluid.spacing=0.03",
                          std::string("search.neighbour_list=") + list});
        return Simulation(scene, Backend::Cpu).wallLanes();
    };
    EXPECT_EQ(lanes("perea_cordero", "on"), 2);
    EXPECT_EQ(lanes("oger2006", "on"), 2);
    EXPECT_EQ(lanes("perea_cordero", "off"), 2);
    EXPECT_EQ(lanes("akinci2012", "on"), 4);
    const SceneDesc fractions = test::loadPreset(
        "dam_break", {"boundary.method=perea_cordero", "fluid.spacing=0.03",
                      "boundary.perea_cordero.wall_density=kernel_fraction", "boundary.perea_cordero.wall_force=none"});
    EXPECT_EQ(Simulation(fractions, Backend::Cpu).wallLanes(), 4);
}

TEST(WallSelection, AutoOnTheCpuAndBeyondOneWaveOnCuda) {
    for (bool ghostList : {false, true}) {
        EXPECT_TRUE(wantsWallSelection(AutoOnOff::Auto, Backend::Cpu, 1000, 0, ghostList));
        // An H100: 132 multiprocessors x 2048 threads. Below a wave only the ghost list's rows want it.
        EXPECT_EQ(wantsWallSelection(AutoOnOff::Auto, Backend::Cuda, 108262, 132 * 2048, ghostList),
                  ghostList);
        EXPECT_TRUE(wantsWallSelection(AutoOnOff::Auto, Backend::Cuda, 1017520, 132 * 2048, ghostList));
        EXPECT_TRUE(wantsWallSelection(AutoOnOff::On, Backend::Cuda, 100, 132 * 2048, ghostList));
        EXPECT_FALSE(wantsWallSelection(AutoOnOff::Off, Backend::Cpu, 1000000, 0, ghostList));
        EXPECT_FALSE(wantsWallSelection(AutoOnOff::Off, Backend::Cuda, 108262, 132 * 2048, ghostList));
    }
}

// The selection's buffer holds its count and a quarter more (IndexSelection::makeRoom), not one
// index per particle: it grows with the count, never shrinks, and keeps the indices in order.
TEST(WallSelection, RoomFollowsTheCountNotTheParticles) {
    const int n = 100000;
    IndexSelection selection(Backend::Cpu);
    int grown = 0, most = 0;
    for (const int every : {10, 2, 10}) {
        const IndexList list = selection.select("test", n, [every](int i) { return i % every == 0; });
        const int count = (n + every - 1) / every;
        most = std::max(most, count);
        ASSERT_EQ(list.count, count) << every;
        for (int k = 0; k < count; ++k) ASSERT_EQ(list.index[k], k * every) << every;
        EXPECT_GE(selection.room(), count) << every;
        EXPECT_LE(selection.room(), most + most / 4 + 1024) << every;
        EXPECT_GE(selection.room(), grown) << "never shrinks";
        grown = selection.room();
        EXPECT_EQ(selection.bytes(), size_t(selection.room()) * sizeof(int)) << "no bits on the CPU";
    }
    EXPECT_LT(grown, n);
    // In a run: the dam break's wall selection holds far fewer indices than particles.
    Simulation sim(test::loadPreset("dam_break", {"fluid.spacing=0.04", "search.wall_selection=on"}), Backend::Cpu);
    most = 0;
    for (int i = 0; i < 10; ++i) {
        sim.step();
        most = std::max(most, sim.wallParticleCount());
    }
    size_t held = 0;
    for (const auto& [name, bytes] : sim.memoryBreakdown())
        if (name == "wall_particles") held = bytes;
    EXPECT_GE(held, size_t(most) * sizeof(int));
    EXPECT_LE(held, size_t(most + most / 4 + 1024) * sizeof(int));
}

TEST(WallSelection, BitIdenticalToEveryParticle) { expectWallSelectionMatchesAll(Backend::Cpu); }

TEST(WallSelection, BitIdenticalToEveryParticleOnCuda) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    expectWallSelectionMatchesAll(Backend::Cuda, "fluid.spacing=0.02");
}

// The lean fluid layout (FluidArrays): with symplectic Euler the restriction reads r^n from
// xEval and XSPH and the restricted velocity write into xPred, instead of a saved copy and a
// spare array. Both layouts must give the same state, bit for bit, with the restricting models
// and XSPH, and the lean one holds one Vec4 array less and no sort buffers of the fluid grid.
TEST(FluidLayout, LeanIsBitIdenticalToTheSeparateStartCopy) {
    for (const char* method : {"perea_cordero", "becker2009"}) {
        const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.04", "fluid.viscosity=xsph",
                                                               std::string("boundary.method=") + method});
        Simulation lean(scene, Backend::Cpu), separate(scene, Backend::Cpu, FluidLayout::SeparateStart);
        for (int i = 0; i < 30; ++i) {
            lean.step();
            separate.step();
        }
        const SimState a = lean.state(), b = separate.state();
        ASSERT_EQ(a.x.size(), b.x.size());
        EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4))) << method;
        EXPECT_EQ(0, std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4))) << method;
        EXPECT_EQ(0, std::memcmp(a.a.data(), b.a.data(), a.a.size() * sizeof(Vec4))) << method;
        EXPECT_EQ(0, std::memcmp(a.p.data(), b.p.data(), a.p.size() * sizeof(float))) << method;
        auto bytes = [](const Simulation& s, const std::string& name) {
            for (const auto& [n, b] : s.memoryBreakdown())
                if (n == name) return b;
            return size_t(0);
        };
        EXPECT_EQ(bytes(lean, "fluid.swap4"), 0u);
        EXPECT_EQ(bytes(separate, "fluid.swap4"), a.x.size() * sizeof(Vec4));
        EXPECT_EQ(bytes(lean, "grid.sort"), 0u);
    }
}

// output.acceleration = false drops the last step's acceleration (16 B a particle): the state
// is the same bit for bit (symplectic Euler never reads it), the snapshot says that it holds
// none, a resumed run continues bit-identically, and the exports leave the field out.
TEST(FluidLayout, WithoutTheAccelerationTheStateAndTheResumeAreTheSame) {
    const std::string pc = "--set boundary.method=perea_cordero --set fluid.viscosity=xsph";
    const std::string off = pc + " --set output.acceleration=false";
    const SimState kept = readSnapshot(runSnapshot("accel_on", pc, "", 40));
    const std::string straight = runSnapshot("accel_off", off, "", 40);
    const SimState dropped = readSnapshot(straight);
    ASSERT_EQ(kept.x.size(), dropped.x.size());
    EXPECT_EQ(kept.a.size(), kept.x.size());
    EXPECT_TRUE(dropped.a.empty());
    EXPECT_EQ(0, std::memcmp(kept.x.data(), dropped.x.data(), kept.x.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(kept.v.data(), dropped.v.data(), kept.v.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(kept.p.data(), dropped.p.data(), kept.p.size() * sizeof(float)));

    const std::string out = test::tempDir("accel_off_resumed");
    std::string log;
    const std::string base = "run " + test::presetPath("dam_break") + " " + kSmallDamBreak + " " + off;
    ASSERT_EQ(test::runOrilla(base + " --steps 25 --out " + out, &log), 0) << log;
    ASSERT_EQ(test::runOrilla(base + " --steps 40 --resume " + out, &log), 0) << log;
    EXPECT_EQ(test::readText(straight), test::readText(out + "/snapshots/step_000000040.bin"));

    for (const bool keep : {true, false}) {
        const std::string dir = test::tempDir(keep ? "accel_vtu_on" : "accel_vtu_off");
        ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " " + kSmallDamBreak +
                                      " --steps 3 --export vtu" +
                                      (keep ? "" : " --set output.acceleration=false") + " --out " + dir,
                                  &log),
                  0)
            << log;
        const std::string vtu = test::readText(dir + "/exports/particles_00000.vtu");
        ASSERT_FALSE(vtu.empty());
        EXPECT_EQ(vtu.find("\"acceleration\"") != std::string::npos, keep) << (keep ? "kept" : "dropped");
    }
}

TEST(StateIo, SnapshotRoundTripAndContinuation) {
    const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.05"});
    Simulation a(scene, Backend::Cpu);
    for (int i = 0; i < 10; ++i) a.step();
    const std::string path = test::tempDir("state_io") + "/s.bin";
    writeSnapshot(path, a.state());
    const SimState back = readSnapshot(path);
    const SimState orig = a.state();
    ASSERT_EQ(back.x.size(), orig.x.size());
    EXPECT_EQ(back.step, orig.step);
    EXPECT_EQ(back.time, orig.time);
    EXPECT_EQ(0, std::memcmp(back.x.data(), orig.x.data(), orig.x.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(back.v.data(), orig.v.data(), orig.v.size() * sizeof(Vec4)));
    EXPECT_EQ(back.id, orig.id);
    Simulation b(scene, Backend::Cpu);
    b.setState(back);
    for (int i = 0; i < 5; ++i) {
        a.step();
        b.step();
    }
    const SimState sa = a.state(), sb = b.state();
    EXPECT_EQ(0, std::memcmp(sa.x.data(), sb.x.data(), sa.x.size() * sizeof(Vec4)));
    EXPECT_EQ(0, std::memcmp(sa.v.data(), sb.v.data(), sa.v.size() * sizeof(Vec4)));
}

TEST(StateIo, CorruptOrMismatchedSnapshotsAreRejected) {
    const std::string dir = test::tempDir("state_bad");
    std::ofstream(dir + "/junk.bin") << "not a snapshot";
    EXPECT_THROW(readSnapshot(dir + "/junk.bin"), Error);
    const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.05"});
    Simulation a(scene, Backend::Cpu);
    writeSnapshot(dir + "/ok.bin", a.state());
    const std::string full = test::readText(dir + "/ok.bin");
    std::ofstream(dir + "/cut.bin", std::ios::binary) << full.substr(0, full.size() / 2);
    EXPECT_THROW(readSnapshot(dir + "/cut.bin"), Error);
    const SceneDesc other = test::loadPreset("dam_break", {"fluid.spacing=0.06"});
    Simulation b(other, Backend::Cpu);
    try {
        b.setState(readSnapshot(dir + "/ok.bin"));
        FAIL() << "a snapshot of another particle count was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("fluid particles"), std::string::npos);
    }
}

}  // namespace
