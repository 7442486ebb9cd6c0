// Render snapshots (output.snapshot_precision compact | half; sim/state_io.h): the binary16 codec;
// a state written compact comes back bit for bit and half within the documented bounds, at the
// documented sizes; a half run's periodic snapshots are half (step 0 and the end full), `render
// --from` draws them (frames within the golden tolerance of the full run's), and --resume
// continues from the latest full snapshot or refuses, naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "app/runner.h"
#include "sim/scene_loader.h"
#include "sim/state_io.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

const std::string kScene = " --set fluid.spacing=0.04 --set output.snapshot_every=0.02";

}  // namespace

TEST(SnapshotPrecision, HalfFloatCodecRoundsToNearestEven) {
    EXPECT_EQ(floatToHalf(1.f), 0x3c00);
    EXPECT_EQ(floatToHalf(-2.f), 0xc000);
    EXPECT_EQ(floatToHalf(65504.f), 0x7bff);  // the largest half
    EXPECT_EQ(floatToHalf(65519.f), 0x7bff);
    EXPECT_EQ(floatToHalf(65520.f), 0x7c00);                         // the midpoint to 65536: even, infinity
    EXPECT_EQ(floatToHalf(std::ldexp(1.f, -24)), 0x0001);            // the smallest subnormal
    EXPECT_EQ(floatToHalf(std::ldexp(1.f, -14)), 0x0400);            // the smallest normal
    EXPECT_EQ(floatToHalf(1.f + std::ldexp(1.f, -11)), 0x3c00);      // a tie: down to even
    EXPECT_EQ(floatToHalf(1.f + 3 * std::ldexp(1.f, -11)), 0x3c02);  // a tie: up to even
    EXPECT_EQ(floatToHalf(std::nanf("")) & 0x7c00, 0x7c00);
    // Every half survives the round trip through float.
    for (uint32_t h = 0; h < 0x10000; ++h) {
        if ((h & 0x7c00) == 0x7c00 && (h & 0x3ff)) continue;  // NaNs
        ASSERT_EQ(floatToHalf(halfToFloat(uint16_t(h))), h) << std::hex << h;
    }
}

// A dam break after 30 steps: compact bit for bit; half within 2^-11 spacing per coordinate (plus
// the float32 rounding of the coordinate), 2^-11 relative in velocity, rho / rho0 - 1 and
// pressure; the files at the documented bytes per particle.
TEST(SnapshotPrecision, RoundTripWithinTheDocumentedBound) {
    const SceneDesc scene = test::loadPreset("dam_break", {"fluid.spacing=0.04"});
    Simulation sim(scene, Backend::Cpu);
    for (int k = 0; k < 30; ++k) sim.step();
    const SimState s = sim.state();
    const std::vector<float> rho = sim.density();
    const size_t n = s.x.size();
    const std::string dir = test::tempDir("snapshot_precision");
    RenderSnapshotInfo info;
    info.spacing = scene.fluid.spacing;
    info.restDensity = scene.fluid.restDensity;
    info.evaluated = true;
    writeSnapshot(dir + "/full.bin", s);
    info.precision = SnapshotPrecision::Compact;
    writeRenderSnapshot(dir + "/compact.bin", s, rho, info);
    info.precision = SnapshotPrecision::Half;
    writeRenderSnapshot(dir + "/half.bin", s, rho, info);
    EXPECT_EQ(snapshotPrecision(dir + "/full.bin"), SnapshotPrecision::Full);
    EXPECT_EQ(snapshotPrecision(dir + "/compact.bin"), SnapshotPrecision::Compact);
    EXPECT_EQ(snapshotPrecision(dir + "/half.bin"), SnapshotPrecision::Half);

    const SimState c = readSnapshot(dir + "/compact.bin");
    EXPECT_EQ(c.precision, SnapshotPrecision::Compact);
    ASSERT_EQ(c.x.size(), n);
    ASSERT_EQ(c.rho.size(), n);
    EXPECT_EQ(c.step, s.step);
    EXPECT_EQ(c.time, s.time);
    size_t differing = 0;
    for (size_t i = 0; i < n; ++i)
        differing += std::memcmp(&c.x[i], &s.x[i], 12) != 0 || std::memcmp(&c.v[i], &s.v[i], 12) != 0 ||
                     c.rho[i] != rho[i] || c.p[i] != s.p[i];
    EXPECT_EQ(differing, 0u);

    const SimState h = readSnapshot(dir + "/half.bin");
    EXPECT_EQ(h.precision, SnapshotPrecision::Half);
    ASSERT_EQ(h.x.size(), n);
    ASSERT_EQ(h.rho.size(), n);
    // The half file groups the particles by block: each comes back matched to its original, the
    // nearest one (particles lie about a spacing apart, the bound is 5e-4 of one).
    const double dp = scene.fluid.spacing, u = std::ldexp(1.0, -11);
    float pmax = 0;
    for (float p : s.p) pmax = std::max(pmax, std::fabs(p));
    const double pscale = pmax / 16384.0;
    std::vector<char> used(n, 0);
    double worstX = 0;
    size_t unmatched = 0, outside = 0;
    for (size_t r = 0; r < n; ++r) {
        size_t best = n;
        double bestD = 1e30;
        for (size_t i = 0; i < n; ++i) {
            if (used[i]) continue;
            const double d =
                std::max({std::fabs(double(h.x[r].x) - s.x[i].x), std::fabs(double(h.x[r].y) - s.x[i].y),
                          std::fabs(double(h.x[r].z) - s.x[i].z)});
            if (d < bestD) bestD = d, best = i;
        }
        if (best == n) {
            ++unmatched;
            continue;
        }
        used[best] = 1;
        const size_t i = best;
        // The bound: 2^-11 dp from the half, half an ulp of the float32 coordinate from the sum.
        for (int a = 0; a < 3; ++a) {
            const float orig = a == 0 ? s.x[i].x : a == 1 ? s.x[i].y : s.x[i].z;
            const float back = a == 0 ? h.x[r].x : a == 1 ? h.x[r].y : h.x[r].z;
            const double bound = u * dp + 0.5 * (std::nextafter(std::fabs(orig), 1e30f) - std::fabs(orig));
            const double err = std::fabs(double(back) - orig);
            worstX = std::max(worstX, err / dp);
            outside += err > bound * (1 + 1e-6);
        }
        const float* v0 = &s.v[i].x;
        const float* v1 = &h.v[r].x;
        for (int a = 0; a < 3; ++a) outside += std::fabs(v1[a] - v0[a]) > u * std::fabs(v0[a]) + 6e-8;
        const double e0 = rho[i] / info.restDensity - 1.0, e1 = h.rho[r] / info.restDensity - 1.0;
        outside += std::fabs(e1 - e0) > u * std::fabs(e0) + 1e-6;  // + the float32 of rho0 (1 + e)
        outside += std::fabs(double(h.p[r]) - s.p[i]) > u * std::fabs(s.p[i]) + 6e-8 * pscale + 1e-3;
    }
    EXPECT_EQ(unmatched, 0u);
    EXPECT_EQ(outside, 0u) << "values beyond the documented bounds";
    EXPECT_LE(worstX, 4.9e-4 + 1e-6);
    EXPECT_EQ(h.bodies.size(), s.bodies.size());

    // Sizes: compact 32 bytes a particle, half 16 plus 16 a block of 4^3 spacings, after a header
    // of 60 bytes; the full state at least 56 a particle (8 more with wall fields) after 40.
    const double full = double(fs::file_size(dir + "/full.bin")),
                 compact = double(fs::file_size(dir + "/compact.bin")),
                 half = double(fs::file_size(dir + "/half.bin"));
    EXPECT_EQ(compact, 60 + 32.0 * n);
    EXPECT_GE(full, 40 + 56.0 * n);
    EXPECT_EQ(std::fmod(half - 60 - 8 - 16.0 * n, 16.0), 0.0);
    EXPECT_LT(half, 60 + 8 + 18.0 * n);
    EXPECT_GT(full / half, 3.0);
    std::printf(
        "[ measured ] %zu particles: full %.2f, compact %.2f, half %.2f bytes/particle (full/half %.2fx)\n",
        n, full / n, compact / n, half / n, full / half);
    // setState takes a render snapshot for drawing: its density is the simulation's.
    Simulation other(scene, Backend::Cpu);
    other.setState(c);
    EXPECT_TRUE(other.density() == c.rho);
}

// The bound holds whatever the domain: positions spread over a 10 m box at a 2 mm spacing
// (blocks up to 625 from the origin, on both sides of it), in a fixed pseudo-random order.
TEST(SnapshotPrecision, HalfPositionsAreWithinTheBoundAnywhere) {
    SimState s;
    const size_t n = 4000;
    uint64_t seed = 12345;
    auto uniform = [&] {  // 64-bit LCG (Knuth's MMIX constants): a fixed sequence
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        return double(seed >> 11) / double(1ull << 53);
    };
    for (size_t i = 0; i < n; ++i) {
        s.x.push_back(Vec4{float(10 * uniform() - 5), float(10 * uniform() - 5), float(10 * uniform() - 5), 0.f});
        s.v.push_back(Vec4{});
        s.p.push_back(0.f);
    }
    RenderSnapshotInfo info;
    info.precision = SnapshotPrecision::Half;
    info.spacing = 0.002f;
    const std::string path = test::tempDir("snapshot_anywhere") + "/half.bin";
    writeRenderSnapshot(path, s, {}, info);
    const SimState h = readSnapshot(path);
    ASSERT_EQ(h.x.size(), n);
    EXPECT_TRUE(h.rho.empty());  // not evaluated: render --from evaluates it
    // Back in block order: match each to the original within the bound (positions lie far apart).
    std::vector<char> used(n, 0);
    size_t matched = 0;
    const double u = std::ldexp(1.0, -11) * info.spacing;
    for (size_t r = 0; r < n; ++r)
        for (size_t i = 0; i < n; ++i) {
            if (used[i]) continue;
            bool within = true;
            for (int a = 0; a < 3 && within; ++a) {
                const float orig = (&s.x[i].x)[a], back = (&h.x[r].x)[a];
                const double ulp = std::nextafter(std::fabs(orig), 1e30f) - std::fabs(orig);
                within = std::fabs(double(back) - orig) <= u + 0.5 * ulp;
            }
            if (within) {
                used[i] = 1;
                ++matched;
                break;
            }
        }
    EXPECT_EQ(matched, n) << "positions beyond 2^-11 spacing plus half an ulp of float32";
}

// A half-precision run: step 0 and the end full, the snapshots between half; `render --from`
// draws every one, within the golden tolerance of the frames of the same run at full precision
// (compact: byte for byte) and, coloured by density, of a direct render;
// --resume continues from the latest full snapshot (the end's removed: a killed run) to the same
// final state, and refuses when there is none, naming the file.
TEST(SnapshotPrecision, HalfRunRendersAndResumesFromFullSnapshots) {
    const std::string half = test::tempDir("snap_half"), full = test::tempDir("snap_full");
    const std::string scene = test::presetPath("dam_break");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + scene + kScene + " --time 0.08 --quiet --out " + full, &log), 0)
        << log;
    ASSERT_EQ(test::runOrilla("run " + scene + kScene +
                                  " --set output.snapshot_precision=half --time 0.08 --quiet "
                                  "--out " +
                                  half,
                              &log),
              0)
        << log;
    const std::vector<std::string> snaps = app::listSnapshots(half);
    ASSERT_GE(snaps.size(), 5u);
    EXPECT_EQ(app::listSnapshots(full).size(), snaps.size());
    EXPECT_EQ(snapshotPrecision(snaps.front()), SnapshotPrecision::Full);
    EXPECT_EQ(snapshotPrecision(snaps.back()), SnapshotPrecision::Full);
    uintmax_t halfBytes = 0, fullBytes = 0;
    for (size_t k = 1; k + 1 < snaps.size(); ++k) {
        EXPECT_EQ(snapshotPrecision(snaps[k]), SnapshotPrecision::Half) << snaps[k];
        halfBytes += fs::file_size(snaps[k]);
        fullBytes += fs::file_size(app::listSnapshots(full)[k]);
    }
    EXPECT_GT(double(fullBytes) / halfBytes, 3.0);
    const Json info = Json::parse(test::readText(half + "/run.json"));
    EXPECT_EQ(info.at("snapshot_precision"), "half");

    // Frames of both runs' snapshots: as many as snapshots, and alike within the golden tolerance.
    const std::string render = "render " + full + "/params.json --from ";
    ASSERT_EQ(test::runOrilla(render + full + " --size 192x108 --quiet --out " + full + "/pic", &log), 0)
        << log;
    ASSERT_EQ(
        test::runOrilla("render " + half + "/params.json --from " + half + " --size 192x108 --quiet --out " +
                            half + "/pic --compare " + full + "/pic/frames",
                        &log),
        0)
        << log;
    size_t frames = 0;
    for (const auto& e : fs::directory_iterator(half + "/pic/frames"))
        frames += e.path().extension() == ".png";
    EXPECT_EQ(frames, snaps.size());
    const Json rendered = Json::parse(test::readText(half + "/pic/render.json"));
    EXPECT_EQ(rendered.at("compare").at("differing").get<long>(), 0) << rendered.dump(2);

    // Compact snapshots draw the full run's frames byte for byte (exact positions and velocities);
    // coloured by density, a half run's frames (its snapshots' own densities) agree within the
    // golden tolerance with a direct render of the same states (snapshot_every = 1 / fps).
    const std::string compact = test::tempDir("snap_compact"), direct = test::tempDir("snap_direct");
    ASSERT_EQ(test::runOrilla("run " + scene + kScene +
                                  " --set output.snapshot_precision=compact --time 0.08 "
                                  "--quiet --out " +
                                  compact,
                              &log),
              0)
        << log;
    EXPECT_EQ(snapshotPrecision(app::listSnapshots(compact)[1]), SnapshotPrecision::Compact);
    ASSERT_EQ(test::runOrilla("render " + compact + "/params.json --from " + compact +
                                  " --size 192x108 --quiet "
                                  "--tolerance 0,0 --compare " +
                                  full + "/pic/frames",
                              &log),
              0)
        << log;
    ASSERT_EQ(test::runOrilla("render " + scene + kScene +
                                  " --fps 50 --time 0.08 --color density --size 192x108 "
                                  "--quiet --out " +
                                  direct,
                              &log),
              0)
        << log;
    ASSERT_EQ(test::runOrilla("render " + half + "/params.json --from " + half +
                                  " --color density --size 192x108 "
                                  "--quiet --out " +
                                  half + "/density --compare " + direct + "/frames",
                              &log),
              0)
        << log;
    EXPECT_EQ(
        Json::parse(test::readText(half + "/density/render.json")).at("compare").at("compared").get<long>(),
        long(snaps.size()));

    // A killed run (no final snapshot): the resume says why it goes back to step 0 and ends where
    // the uninterrupted run ended.
    const std::string finalBytes = test::readText(snaps.back());
    fs::remove(snaps.back());
    ASSERT_EQ(test::runOrilla("run " + half + "/params.json --resume " + half + " --time 0.08", &log), 0)
        << log;
    EXPECT_NE(log.find("cannot be resumed from; continuing from the latest full snapshot, " + snaps.front()),
              std::string::npos)
        << log;
    EXPECT_TRUE(test::readText(snaps.back()) == finalBytes) << "the resumed run's final state differs";
    EXPECT_EQ(app::listSnapshots(half).size(), snaps.size());

    // No full snapshot left: refused, naming the latest file.
    for (const std::string& s : app::listSnapshots(half))
        if (snapshotPrecision(s) == SnapshotPrecision::Full) fs::remove(s);
    ASSERT_EQ(test::runOrilla("run " + half + "/params.json --resume " + half + " --time 0.1", &log), 1)
        << log;
    EXPECT_NE(log.find(app::listSnapshots(half).back() + ": a half render snapshot"), std::string::npos)
        << log;
    EXPECT_NE(log.find("cannot be resumed from"), std::string::npos) << log;

    // The key is validated like every choice: the message names the field and the choices.
    EXPECT_EQ(test::runOrilla("run " + scene + " --set output.snapshot_precision=quarter --steps 1 --out " +
                                  half + "/bad",
                              &log),
              1);
    EXPECT_NE(
        log.find("dam_break.json: /output/snapshot_precision: unknown value 'quarter' (expected one of: "
                 "full, compact, half)"),
        std::string::npos)
        << log;
}
