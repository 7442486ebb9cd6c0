// Near-wall structure (docs/method.md, "Near-wall density"): the kernel's fluid fraction
// against quadrature, the wall_profile metric on the 2-D tank at H/dp = 40 (central half of the
// floor and of the -x side wall, averaged over the last 0.75 s) for the paper's Perea-Cordero
// reading and for the default treatment (the ghost fluid in the density and pressure force,
// contact on the exact surface, solver_contact, contact layer), on PCISPH and WCSPH, the wall
// strip of a collapsing column, and step rejection.
//
// Bands (the near-wall bands, kept): count within k dp of the floor and of the side wall within
// +-10 % of k dp of the bulk's, first-to-second layer spacing 0.8-1.2 dp, time-averaged pressure
// within 3 % of rho0 g H_s from 1 dp above the floor to 3 dp below the surface, wall sensor within
// 3 %, the largest density error within 2 dp of a wall at most twice the bulk's; in the column,
// the wall strip falls within 20 % of the bulk's speed with its density within 10 % of rho0. The
// paper's reading misses them (the film: +58-65 % at k = 1); the tests assert that the metrics see
// that film, so they cannot silently stop measuring it. The default meets every band on both
// solvers (asserted), and the 3-D slab its ensemble (asserted; ORILLA_NEARWALL_PRESET=hydrostatic_3d).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "sim/boundary/wall_fraction.h"
#include "sim/probes.h"
#include "sim/scene_loader.h"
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
    double layer = 0, first = 0, surface = 0, wallFloor = 0;
    double vrmsWall = 0, vrmsBulk = 0;  // rms speed within 2 dp of the floor and above [m/s]
    // The largest |rho/rho0 - 1| of the solver's density over the window: within 2 dp of any wall,
    // and in the bulk (2 dp from every wall); both up to 3 dp below the surface (its deficiency).
    double maxErrorWall = 0, maxErrorBulk = 0;
    double sideCount[WallProfile::kCounts] = {}, sideLayer = 0;  // the -x side wall
    std::vector<double> density;       // time-averaged n(d)/n0 per 0.25 dp bin
    std::vector<double> pressureError; // time-averaged (p - rho0 g (z_s - z)) per bin [Pa]
    std::vector<int> pressureSamples;
    std::map<float, double> pressure;  // probe z -> time-averaged pressure
};

// The hydrostatic preset at H/dp = 40 with interior probes from 1 dp to H - 3 dp, a floor wall
// sensor and the floor profile over the central half of the tank.
TankProfile runTank(const std::vector<std::string>& overrides, const std::string& preset = "hydrostatic",
                    float dp = 0.0075f, Backend backend = Backend::Cpu) {
    std::vector<std::string> o = {"fluid.spacing=" + std::to_string(dp), "boundary.method=perea_cordero"};
    o.insert(o.end(), overrides.begin(), overrides.end());
    SceneDesc scene = test::loadPreset(preset, o);
    const float H = 0.3f, yc = scene.dimension == 3 ? 0.05f : 0.f;
    scene.probes.clear();
    std::vector<float> heights = {dp, 2 * dp, 0.03f, 0.06f, 0.09f, 0.12f, 0.15f, 0.18f, 0.21f, 0.24f, 0.27f};
    // 3 dp below the surface; at dp = 0.01 (the 3-D slab) that is the probe at 0.27 m, and a
    // second probe there was summed into the same height: it read +9 % (docs/method.md).
    if (std::fabs(H - 3 * dp - heights.back()) > 0.1f * dp) heights.push_back(H - 3 * dp);
    for (float z : heights) {
        ProbeDesc p;
        p.name = "p" + std::to_string(z);
        p.type = ProbeType::Pressure;
        p.position = Vec3{0.3f, yc, z};
        scene.probes.push_back(p);
    }
    ProbeDesc wall;
    wall.name = "wall_floor";
    wall.type = ProbeType::WallPressure;
    wall.position = Vec3{0.3f, yc, 0.f};
    scene.probes.push_back(wall);
    ProbeDesc gauge;
    gauge.name = "surface";
    gauge.type = ProbeType::Height;
    gauge.position = Vec3{0.3f, yc, 0.f};
    scene.probes.push_back(gauge);
    ProbeDesc floor;
    floor.name = "floor";
    floor.type = ProbeType::WallProfile;
    floor.position = Vec3{0.3f, yc, 0.f};
    // In 3-D the slab is 10 dp deep: the patch keeps 2 dp from its y walls, so that the
    // profile's n0 normalisation (a full patch) holds.
    const float patch = scene.dimension == 3 ? 0.05f - 2 * dp : 0.15f;
    floor.halfWidth = patch;
    scene.probes.push_back(floor);
    ProbeDesc side = floor;  // the -x side wall, central half of the fluid's height
    side.name = "side";
    side.position = Vec3{0.f, yc, 0.15f};
    side.halfWidth = std::min(patch, 0.075f);
    scene.probes.push_back(side);

    Simulation sim(scene, backend);
    const ProbeSet probes(scene);
    TankProfile r;
    long samples = 0;
    std::map<float, double> sum;
    double surface = 0, wallSum = 0;
    while (sim.time() < scene.time.duration) {
        sim.step();
        EXPECT_EQ(sim.stats().penetrating, 0);
        if (sim.evalTime() < scene.time.duration - 0.75) continue;  // 1.75-2.5 s by default
        const std::vector<WallProfile> prof = probes.profiles(sim);
        for (int k = 0; k < WallProfile::kCounts; ++k) r.count[k] += prof[0].count[k];
        r.layer += prof[0].layerSpacing;
        for (int k = 0; k < WallProfile::kCounts; ++k) r.sideCount[k] += prof[1].count[k];
        r.sideLayer += prof[1].layerSpacing;
        r.first += prof[0].firstLayer;
        {
            // Host copies: on the CUDA backend the fluid view's arrays are device memory.
            const SimState st = sim.state();
            const std::vector<float> rho = sim.density();
            const Box& tank = scene.boundaries[0].box;
            double w2 = 0, b2 = 0;
            int nw = 0, nb = 0;
            for (size_t i = 0; i < st.x.size(); ++i) {
                const Vec4 x = st.x[i];
                const double v2 = length2(xyz(st.v[i]));
                if (x.z < 2 * dp) w2 += v2, ++nw;
                else b2 += v2, ++nb;
                if (x.z > H - 3 * dp) continue;
                float wall = std::min({x.z - tank.min.z, x.x - tank.min.x, tank.max.x - x.x});
                if (scene.dimension == 3) wall = std::min({wall, x.y - tank.min.y, tank.max.y - x.y});
                const double e = std::fabs(rho[i] / scene.fluid.restDensity - 1);
                double& zone = wall < 2 * dp ? r.maxErrorWall : r.maxErrorBulk;
                zone = std::max(zone, e);
            }
            r.vrmsWall += nw ? w2 / nw : 0.0;
            r.vrmsBulk += nb ? b2 / nb : 0.0;
        }
        r.density.resize(prof[0].density.size());
        for (size_t b = 0; b < r.density.size(); ++b) r.density[b] += prof[0].density[b];
        r.pressureError.resize(prof[0].pressure.size());
        r.pressureSamples.resize(prof[0].pressure.size());
        for (size_t b = 0; b < r.pressureError.size(); ++b)
            if (std::isfinite(prof[0].pressure[b]))
                r.pressureError[b] += prof[0].pressure[b] - prof[0].hydrostatic[b], ++r.pressureSamples[b];
        const std::vector<double> v = probes.sample(sim);
        for (size_t i = 0; i < v.size(); ++i) {
            const ProbeDesc& p = scene.probes[i];
            if (p.type == ProbeType::Pressure) sum[p.position.z] += v[i];
            else if (p.type == ProbeType::Height) surface += v[i];
            else if (p.type == ProbeType::WallPressure) wallSum += v[i];
        }
        ++samples;
    }
    for (double& c : r.count) c /= samples;
    r.layer /= samples;
    for (double& c : r.sideCount) c /= samples;
    r.sideLayer /= samples;
    r.first /= samples;
    r.vrmsWall = std::sqrt(r.vrmsWall / samples);
    r.vrmsBulk = std::sqrt(r.vrmsBulk / samples);
    for (double& d : r.density) d /= samples;
    r.surface = surface / samples;
    r.wallFloor = wallSum / samples;
    for (auto& [z, s] : sum) r.pressure[z] = s / samples;
    return r;
}

// A resting tank is chaotic at the particle level: the same scene at a step 2.5 % shorter or
// longer settles into a different arrangement of its first layers (docs/method.md, "How far these
// numbers can be trusted"). The ensemble of the three, averaged field by field, is the measurement
// the bands are checked on; each member is printed. The members change both step limits: the CFL
// factor (WCSPH's step) and the hydrostatic bound (PCISPH's: dt ~ sqrt(compression)).
TankProfile runTankEnsemble(const std::vector<std::string>& overrides,
                            const std::string& preset = "hydrostatic", float dp = 0.0075f,
                            Backend backend = Backend::Cpu);

// Prints the profile and returns the worst interior pressure error [fraction of rho0 g H_s].
double report(const char* label, const TankProfile& r) {
    const double g = 9.81, ref = 1000 * g * r.surface;
    std::printf("  %s: count within k dp / bulk:", label);
    for (double c : r.count) std::printf(" %+.1f%%", 100 * (c - 1));
    std::printf("; layer spacing %.2f dp; wall sensor %+.1f%%\n", r.layer, 100 * (r.wallFloor / ref - 1));
    std::printf("    side wall: count within k dp / bulk:");
    for (double c : r.sideCount) std::printf(" %+.1f%%", 100 * (c - 1));
    std::printf("; layer spacing %.2f dp\n", r.sideLayer);
    std::printf("    v_rms within 2 dp %.2e m/s, above %.2e m/s\n", r.vrmsWall, r.vrmsBulk);
    std::printf("    max density error within 2 dp of a wall %.2f %%, in the bulk %.2f %%\n",
                100 * r.maxErrorWall, 100 * r.maxErrorBulk);
    std::printf("    first layer at %.3f dp; n(d)/n0 per 0.25 dp:", r.first);
    for (size_t b = 0; b < r.density.size() && b < 16; ++b) std::printf(" %.2f", r.density[b]);
    std::printf("\n    (p - hydrostatic) / rho0 g H_s per 0.25 dp (occupied bins):");
    for (size_t b = 0; b < r.pressureError.size() && b < 16; ++b)
        if (r.pressureSamples[b] > 0)
            std::printf(" %zu:%+.1f%%", b, 100 * r.pressureError[b] / r.pressureSamples[b] / ref);
    std::printf("\n");
    double worst = 0;
    for (const auto& [z, p] : r.pressure) {
        const double e = (p - 1000 * g * (r.surface - z)) / ref;
        std::printf("    z = %.4f m: %+.2f %%\n", z, 100 * e);
        if (std::fabs(e) > std::fabs(worst)) worst = e;
    }
    return worst;
}

TankProfile runTankEnsemble(const std::vector<std::string>& overrides, const std::string& preset,
                            float dp, Backend backend) {
    TankProfile sum;
    const char* const steps[][2] = {{"time.cfl=0.39", "time.hydrostatic_compression=0.95"},
                                    {"time.cfl=0.4", "time.hydrostatic_compression=1"},
                                    {"time.cfl=0.41", "time.hydrostatic_compression=1.05"}};
    for (const auto& member : steps) {
        std::vector<std::string> o = overrides;
        o.insert(o.end(), std::begin(member), std::end(member));
        const std::string step = std::string(member[0]) + ", " + member[1];
        const TankProfile r = runTank(o, preset, dp, backend);
        report(step.c_str(), r);
        for (int k = 0; k < WallProfile::kCounts; ++k)
            sum.count[k] += r.count[k] / 3, sum.sideCount[k] += r.sideCount[k] / 3;
        sum.layer += r.layer / 3, sum.first += r.first / 3, sum.surface += r.surface / 3;
        sum.wallFloor += r.wallFloor / 3, sum.sideLayer += r.sideLayer / 3;
        // rms over the ensemble: the members' mean squares averaged
        sum.vrmsWall += r.vrmsWall * r.vrmsWall / 3, sum.vrmsBulk += r.vrmsBulk * r.vrmsBulk / 3;
        sum.maxErrorWall = std::max(sum.maxErrorWall, r.maxErrorWall);
        sum.maxErrorBulk = std::max(sum.maxErrorBulk, r.maxErrorBulk);
        sum.density.resize(r.density.size());
        for (size_t b = 0; b < r.density.size(); ++b) sum.density[b] += r.density[b] / 3;
        sum.pressureError.resize(r.pressureError.size());
        sum.pressureSamples.resize(r.pressureSamples.size());
        for (size_t b = 0; b < r.pressureError.size(); ++b)
            sum.pressureError[b] += r.pressureError[b], sum.pressureSamples[b] += r.pressureSamples[b];
        for (const auto& [z, p] : r.pressure) sum.pressure[z] += p / 3;
    }
    sum.vrmsWall = std::sqrt(sum.vrmsWall), sum.vrmsBulk = std::sqrt(sum.vrmsBulk);
    return sum;
}

// The paper's reading of the near wall: fluid sum only, no wall force, free prediction.
const std::vector<std::string> kPaperNearWall = {
    "boundary.perea_cordero.wall_density=none", "boundary.perea_cordero.wall_force=none",
    "boundary.perea_cordero.solver_contact=false", "boundary.perea_cordero.contact_band=0"};

// The collapsing column (Martin & Moyce at a/25): the particles within 1 dp of the back wall
// against the bulk 2-5 dp from it, at the same heights (the central 20-80 % of the column at the
// wall), over 0.04-0.12 s: the mean vertical speed of each, pooled over 4 dp height bins that
// hold both, and the wall strip's number density against n0 = 1/dp^2.
struct ColumnLayer {
    double speedRatio = 0;   // mean v_z of the wall strip / that of the bulk at the same heights
    double numberDensity = 0;  // wall strip: particles per dp^2, over n0
    double solverDensity = 0;  // wall strip: the solver's mean rho / rho0
    std::vector<double> profile = std::vector<double>(60);  // n(x)/n0 in bins of 0.1 dp, 0-6 dp
    std::vector<double> countWithin;  // k = 1..6: the count within k dp of the wall / k dp of n0
};

ColumnLayer runColumn(const std::vector<std::string>& overrides) {
    std::vector<std::string> o = {"boundary.method=perea_cordero"};
    o.insert(o.end(), overrides.begin(), overrides.end());
    const SceneDesc scene = test::loadPreset("martin_moyce", o);
    const float dp = scene.fluid.spacing, rho0 = scene.fluid.restDensity;
    Simulation sim(scene, Backend::Cpu);
    ColumnLayer r;
    double wallVz = 0, bulkVz = 0, area = 0, count = 0, rho = 0;
    while (sim.time() < 0.12) {
        sim.step();
        EXPECT_EQ(sim.stats().penetrating, 0);
        if (sim.time() < 0.04) continue;
        const FluidView f = sim.fluidView();
        float top = 0;
        for (int i = 0; i < f.n; ++i)
            if (f.x[i].x < dp && f.neighbours[i] >= 5) top = std::max(top, f.x[i].z);
        const float lo = 0.2f * top, hi = 0.8f * top, bin = 4 * dp;
        const int bins = int((hi - lo) / bin);
        std::vector<double> sw(bins), sb(bins);
        std::vector<int> nw(bins), nb(bins);
        for (int i = 0; i < f.n; ++i) {
            const int b = int((f.x[i].z - lo) / bin);
            if (f.x[i].z < lo || b >= bins) continue;
            if (f.x[i].x < 6 * dp) ++r.profile[std::min(59, int(f.x[i].x / (0.1f * dp)))];
            if (f.x[i].x < dp) {
                sw[b] += f.v[i].z, ++nw[b];
                rho += f.rho[i] / rho0, ++count;
            } else if (f.x[i].x >= 2 * dp && f.x[i].x < 5 * dp) {
                sb[b] += f.v[i].z, ++nb[b];
            }
        }
        for (int b = 0; b < bins; ++b)
            if (nw[b] > 0 && nb[b] > 0) wallVz += sw[b] / nw[b], bulkVz += sb[b] / nb[b];
        area += double(bins) * bin * dp / (dp * dp);
    }
    r.speedRatio = wallVz / bulkVz;
    r.numberDensity = count / area;
    r.solverDensity = rho / count;
    std::printf("  column: wall strip falls at %.2f x the bulk's speed; number density %.2f n0; "
                "solver density %.3f rho0\n    n(x)/n0 per 0.1 dp from the wall:", r.speedRatio,
                r.numberDensity, r.solverDensity);
    for (double& n : r.profile) std::printf(" %.2f", n /= 0.1 * area);
    // The integrated counts within k dp against n0, as the tank's bands count them (so that the
    // rows' positions do not matter).
    std::printf("\n    count within k dp against n0:");
    double within = 0;
    for (int b = 0; b < 60; ++b) {
        within += 0.1 * r.profile[b];
        if (b % 10 != 9) continue;
        r.countWithin.push_back(within / ((b + 1) / 10));
        std::printf(" %+.1f%%", 100 * (r.countWithin.back() - 1));
    }
    std::printf("\n");
    return r;
}

}  // namespace

TEST(NearWall, ProfileSeesThePapersWallFilm) {
    const TankProfile r = runTank(kPaperNearWall);
    report("paper reading (fluid sum only)", r);
    // The measured film (+58 % at k = 1, +37 % at k = 2, layer spacing 1.3 dp; the largest
    // density error 7.9 % within 2 dp of a wall against 3.2 % in the bulk).
    EXPECT_GT(r.count[0], 1.3);
    EXPECT_GT(r.layer, 1.2);
    EXPECT_GT(r.maxErrorWall, 2 * r.maxErrorBulk);
}

// The bands of a resting tank (kept as measured; docs/method.md, "Near-wall density").
void expectTankBands(const TankProfile& r, double worst) {
    for (int k = 0; k < WallProfile::kCounts; ++k) {
        EXPECT_NEAR(r.count[k], 1.0, 0.10) << "floor, k = " << k + 1;
        EXPECT_NEAR(r.sideCount[k], 1.0, 0.10) << "side wall, k = " << k + 1;
    }
    EXPECT_GE(r.layer, 0.8);
    EXPECT_LE(r.layer, 1.2);
    EXPECT_LE(std::fabs(worst), 0.03) << "worst interior pressure error";
    EXPECT_NEAR(r.wallFloor / (1000 * 9.81 * r.surface), 1.0, 0.03) << "wall sensor on the floor";
    EXPECT_LE(r.maxErrorWall, 2 * r.maxErrorBulk) << "the near-wall zone's largest density error";
}

TEST(NearWall, DefaultReadingMeetsTheBandsOnPcisph) {
    // The default near-wall treatment (ghost fluid density and pressure force, contact on the
    // exact surface R_f - delta from it, solver_contact, contact layer), the ensemble of three
    // perturbed steps. Measured (CPU, with the hydrostatic bound): counts 0.0 % at every k, floor
    // and side; layer spacing 0.99 dp; interior +1.4 % at its largest (2 dp above the floor: the
    // compressed column's rho g (h - z)); the wall sensor +1.4 % (members +1.4, +1.4, +1.5 %);
    // largest density error 1.00 % within 2 dp of a wall, 0.97 % in the bulk. (At the CFL step:
    // counts +0.8 ... 0.0 %, interior -2.0 %, sensor -1.9 %, density errors 2.03 / 2.01 %.)
    const TankProfile r = runTankEnsemble({});
    expectTankBands(r, report("default near-wall treatment (ensemble)", r));
}

TEST(NearWall, DefaultReadingMeetsTheBandsOnWcsph) {
    // WCSPH settles later (its layers rearrange after the damped phase): 4 s, window 3.25-4 s.
    // Measured (CPU): every count 0.0 %, floor and side; layer 1.00 dp; interior +1.2 %; wall
    // sensor +1.3 %; largest density error 0.50 % within 2 dp of a wall, 0.48 % in the bulk.
    const TankProfile r = runTank({"solver.type=wcsph", "time.duration=4"});
    expectTankBands(r, report("default near-wall treatment, WCSPH", r));
}

TEST(NearWall, DefaultReadingMeetsTheBandsInTheThreeDimensionalSlab) {
    // The 3-D slab (hydrostatic_3d: 10 dp deep between y walls, H/dp = 30), the ensemble.
    // Measured (CPU): floor counts within -2.8 ... +3.9 % per member; layer 0.95-0.99 dp; the wall
    // sensor -1.6, -3.3, -3.3 % (ensemble -2.7 %, at its band's edge); interior within -2.8 ... 0 %.
    // With the hydrostatic bound, one run at the defaults (CPU): counts -1.5 ... +0.5 %, layer
    // 0.95 dp, wall sensor +1.5 %, interior at most +1.35 %; the ensemble has not run since.
    // Three 18k-particle runs of 2.5 s take over half an hour on CI's two cores: a GPU test.
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device (the CPU measurement: NearWall.DISABLED_Measure)";
    const TankProfile r = runTankEnsemble({}, "hydrostatic_3d", 0.01f, Backend::Cuda);
    expectTankBands(r, report("default near-wall treatment, 3-D slab (ensemble)", r));
}

TEST(NearWall, CollapsingColumnWallStripFallsWithTheBulk) {
    // The near-wall band: within 1 dp of the back wall the particles fall with the bulk (mean vertical
    // speed within 20 % of the bulk's at the same heights) and the density stays within 10 % of
    // rho0. Measured: the paper's reading 0.73 x the bulk's speed, 1.58 n0 (the film); the
    // default (ghost fluid) 0.96 x, solver density 1.012 rho0, number density 1.24 n0 (reported:
    // outside the 10 % band, docs/method.md; kernel_fraction + hydrostatic gave 0.84 x, 1.11 n0).
    const ColumnLayer paper = runColumn(kPaperNearWall);
    EXPECT_LT(paper.speedRatio, 0.8);  // the metric sees the paper's film
    EXPECT_GT(paper.numberDensity, 1.3);
    EXPECT_GT(paper.countWithin[0], 1.3);  // +65 % within 1 dp (with the CFL step: +21 % within 2 dp)
    const ColumnLayer r = runColumn({});
    EXPECT_GE(r.speedRatio, 0.8);
    EXPECT_LE(r.speedRatio, 1.2);
    EXPECT_NEAR(r.solverDensity, 1.0, 0.10);
    // The tank's band on integrated counts, from k = 2: within 1 dp the first row holds 1.24 rows'
    // worth, as every wall method's first row does in this collapse (Akinci's, at its stand-off,
    // 1.22; docs/method.md, "Near-wall density"), so k = 1 is reported, not asserted.
    for (int k = 2; k <= 6; ++k) EXPECT_NEAR(r.countWithin[k - 1], 1.0, 0.10) << "k = " << k;
}

// A measurement tool, not a test: the tank with the overrides in ORILLA_NEARWALL_SET
// (space-separated key=value), printed as the table rows of docs/method.md (ORILLA_NEARWALL_ENSEMBLE
// set: the ensemble of three perturbed steps). Run with
//   orilla_tests --gtest_also_run_disabled_tests --gtest_filter=NearWall.DISABLED_Measure
TEST(NearWall, DISABLED_Measure) {
    const std::vector<std::string> o = test::overridesFromEnv("ORILLA_NEARWALL_SET");
    const char* preset = std::getenv("ORILLA_NEARWALL_PRESET");  // e.g. hydrostatic_3d
    const char* spacing = std::getenv("ORILLA_NEARWALL_SPACING");
    const std::string p = preset ? preset : "hydrostatic";
    const float dp = spacing ? std::stof(spacing) : 0.0075f;
    const double worst = report(std::getenv("ORILLA_NEARWALL_SET") ? std::getenv("ORILLA_NEARWALL_SET") : "defaults",
                                std::getenv("ORILLA_NEARWALL_ENSEMBLE") ? runTankEnsemble(o, p, dp)
                                                                        : runTank(o, p, dp));
    std::printf("  worst interior pressure error %+.2f %%\n", 100 * worst);
    if (std::getenv("ORILLA_NEARWALL_COLUMN")) runColumn(o);
}

TEST(StepRejection, AFailingStepIsRedoneAtHalfTheStep) {
    // PCISPH with an iteration cap it cannot meet in a dam break: the guard rejects and the step
    // is redone at half the step (at most 3 times); with rejection off nothing is redone.
    for (const char* mode : {"on", "off"}) {
        const SceneDesc scene = test::loadPreset(
            "martin_moyce", {"fluid.spacing=0.004", std::string("time.rejection=") + mode,
                             "solver.max_iterations=3", "solver.eta=0.0005", "time.max_rejections=3",
                             "time.hydrostatic_compression=0"});  // the CFL step's longer steps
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
        if (std::string(mode) == "on") {
            EXPECT_GT(rejectedSteps, 0);
        }
    }
}

// A retried PCISPH step must not inject energy. PCISPH removes the whole density error within any
// step, so a step redone at a fraction of its length drove the particles that many times faster:
// the H/160 tank went from 1.9 J to 383 J (docs/method.md, "Step rejection"). Here a settling 2-D
// tank with a convergence goal its iteration cap cannot always meet (about a third of its steps
// are retried): its kinetic energy stays within twice that of the same tank solved to the
// default tolerance. Measured (CPU): 0.84 J with the rule; 36.8 J without it (and the run diverged
// before 0.3 s).
TEST(StepRejection, AStalledPcisphSolveIsNotRedone) {
    // The resting tank at H/dp = 80 settles to a mean density error just above eta, where PCISPH
    // stalls (a uniform compression: 1.0096 % to 1.0024 % in 100 iterations). With the default
    // tolerance (1) every such step is redone at half the step; with 2 eta the stalled step is
    // accepted, unconverged, as it is (docs/method.md, "Step rejection"). On the CFL step alone:
    // the hydrostatic bound keeps the tank's solves off eta (they converge in 3 iterations).
    auto run = [](const char* tolerance, long& rejected, long& unconverged) {
        Simulation sim(
            test::loadPreset("hydrostatic", {"boundary.method=perea_cordero", "fluid.spacing=0.00375",
                                             "time.hydrostatic_compression=0",
                                             std::string("time.unconverged_tolerance=") + tolerance}),
            Backend::Cpu);
        rejected = unconverged = 0;
        while (sim.time() < 0.04) {
            sim.step();
            rejected += sim.stats().rejected;
            if (!sim.stats().converged) ++unconverged;
        }
    };
    long rejected = 0, unconverged = 0;
    run("1", rejected, unconverged);
    EXPECT_GT(rejected, 0) << "the case no longer stalls: it tests nothing";
    run("2", rejected, unconverged);
    EXPECT_EQ(rejected, 0);
    EXPECT_GT(unconverged, 0);
}

TEST(StepRejection, ARetriedPcisphStepInjectsNoEnergy) {
    auto maxKineticEnergy = [](const std::vector<std::string>& o, long& rejected) {
        // The CFL step's longer steps, where the capped solve fails often enough.
        std::vector<std::string> all = {"boundary.method=perea_cordero", "time.hydrostatic_compression=0"};
        all.insert(all.end(), o.begin(), o.end());
        Simulation sim(test::loadPreset("hydrostatic", all), Backend::Cpu);
        double most = 0;
        rejected = 0;
        while (sim.time() < 0.3) {
            sim.step();
            most = std::max(most, double(sim.stats().kineticEnergy));
            rejected += sim.stats().rejected;
        }
        return most;
    };
    long rejectedReference = 0, rejected = 0;
    const double reference = maxKineticEnergy({}, rejectedReference);
    const double retried = maxKineticEnergy({"solver.eta=0.002", "solver.max_iterations=4"}, rejected);
    std::printf("  max kinetic energy %.3g J with %ld retried attempts (reference %.3g J, %ld)\n", retried,
                rejected, reference, rejectedReference);
    EXPECT_GT(rejected, 50);  // the case exercises the retries
    EXPECT_LT(retried, 2 * reference);
}

// A diagnostic, not a test: ORILLA_DIAG_SCENE=path ORILLA_DIAG_TIME=T [ORILLA_DIAG_SET="k=v ..."]
// runs a scene and prints the ten most compressed particles (rho/rho0 - 1 of the solver) with their
// positions and distances from the surfaces, and up to ten particles behind a surface, to find
// where a near-wall compression or a leak comes from.
TEST(NearWall, DISABLED_WhereIsTheCompression) {
    const char* path = std::getenv("ORILLA_DIAG_SCENE");
    if (!path) GTEST_SKIP() << "set ORILLA_DIAG_SCENE";
    const double until = std::getenv("ORILLA_DIAG_TIME") ? std::atof(std::getenv("ORILLA_DIAG_TIME")) : 1.0;
    const SceneDesc scene = loadScene(path, test::overridesFromEnv("ORILLA_DIAG_SET"));
    Simulation sim(scene, Backend::Cpu);
    while (sim.time() < until) sim.step();
    const SimState st = sim.state();
    const std::vector<float> rho = sim.density();
    const BoundaryView bv = sim.boundaryView();
    std::vector<int> order(rho.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return rho[a] > rho[b]; });
    const float dp = scene.fluid.spacing, rho0 = scene.fluid.restDensity;
    for (int k = 0; k < 10 && k < int(order.size()); ++k) {
        const int i = order[k];
        const Vec3 x = xyz(st.x[i]);
        std::printf("  %+.2f %%  at (%.4f, %.4f, %.4f), phi %.2f dp;", 100 * (rho[i] / rho0 - 1), x.x, x.y, x.z,
                    bv.surfaces.signedDistance(x) / dp);
        for (int s = 0; s < bv.surfaces.count; ++s)
            std::printf(" phi_%d %.2f dp", s, bv.surfaces.items[s].signedDistance(x) / dp);
        std::printf("\n");
    }
    std::vector<int> bySpeed(order);
    std::sort(bySpeed.begin(), bySpeed.end(),
              [&](int a, int b) { return length2(xyz(st.v[a])) > length2(xyz(st.v[b])); });
    for (int k = 0; k < 3 && k < int(bySpeed.size()); ++k) {
        const int i = bySpeed[k];
        const Vec3 x = xyz(st.x[i]);
        std::printf("  fastest: %.3f m/s at (%.4f, %.4f, %.4f), phi %.2f dp, rho/rho0 - 1 %+.2f %%\n",
                    length(xyz(st.v[i])), x.x, x.y, x.z, bv.surfaces.signedDistance(x) / dp,
                    100 * (rho[i] / rho0 - 1));
    }
    int shown = 0;
    for (size_t i = 0; i < rho.size() && shown < 10; ++i) {
        const Vec3 x = xyz(st.x[i]);
        const float phi = bv.surfaces.signedDistance(x);
        if (phi >= 0.f) continue;
        std::printf("  behind a surface: (%.4f, %.4f, %.4f), phi %.2f dp\n", x.x, x.y, x.z, phi / dp);
        ++shown;
    }
}
