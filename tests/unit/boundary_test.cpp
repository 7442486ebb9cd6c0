// Box boundaries: samples at no more than the requested spacing, corners and edges present, no
// duplicates, one surface id per face, deterministic; the surface signed distance; the Akinci
// per-sample volumes and the rest distance of the first fluid layer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <variant>
#include <vector>

#include "sim/boundary/akinci2012.h"
#include "sim/boundary/boundary_model.h"
#include "sim/boundary/boundary_set.h"
#include "sim/boundary/ghost_fluid.h"
#include "sim/boundary/plane_fit.h"
#include "sim/boundary/surface.h"
#include "sim/core/select.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

// What a ghost model's prepare pass gives each fluid particle at its evaluation position: the
// nearest surface's (grad phi, phi) and the nearest obstacle within the support.
struct PlanesAtEval {
    std::vector<Vec4> plane;
    std::vector<int> obstacle;
};
PlanesAtEval nearestPlanes(Simulation& sim, bool flat) {
    const FluidView f = sim.fluidView();
    const BoundaryView wall = sim.boundaryView();
    const float far = sim.kernel().supportRadius;
    PlanesAtEval out{std::vector<Vec4>(f.n), std::vector<int>(f.n)};
    for (int i = 0; i < f.n; ++i)
        out.plane[i] =
            wall.surfaces.nearestPlaneAndObstacle(xyz(f.xEval[i]), 1e-3f * far, flat, far, &out.obstacle[i]);
    return out;
}

// Those planes as the ghost fluid reads them (NearestPlanes: stored, no plane beyond the support).
NearestPlanes storedPlanes(const std::vector<Vec4>& plane, const CubicSpline& k) {
    return NearestPlanes::make(plane.data(), nullptr, SurfaceList{}, k.supportRadius, false);
}

BoundaryDesc box(Vec3 lo, Vec3 hi, Orientation orientation = Orientation::Inside) {
    BoundaryDesc b;
    b.name = "b";
    b.box = Box{lo, hi};
    b.orientation = orientation;
    return b;
}

TEST(BoxSampling, SpacingCornersAndIds3D) {
    const float spacing = 0.019f;
    const auto s = sampleBox(box({0, 0, 0}, {0.4f, 0.3f, 0.2f}), 0, 0, spacing, 0.f, 3);
    std::set<std::tuple<float, float, float>> unique;
    std::set<int> surfaces;
    for (const auto& b : s) {
        unique.emplace(b.position.x, b.position.y, b.position.z);
        surfaces.insert(b.surfaceId);
        // On the box surface.
        const Vec3 p = b.position;
        const float d = std::min({p.x, 0.4f - p.x, p.y, 0.3f - p.y, p.z, 0.2f - p.z});
        EXPECT_NEAR(d, 0.f, 1e-6f);
    }
    EXPECT_EQ(unique.size(), s.size());  // shared edges kept once
    EXPECT_EQ(surfaces.size(), 6u);
    for (const Vec3 corner : {Vec3{0, 0, 0}, Vec3{0.4f, 0.3f, 0.2f}, Vec3{0.4f, 0, 0.2f}})
        EXPECT_TRUE(unique.count({corner.x, corner.y, corner.z})) << corner.x << corner.y << corner.z;
    // Every sample's nearest neighbour on its face is at most `spacing` away: count matches
    // the lattice, ceil(L / spacing) intervals per edge.
    const int nx = int(std::ceil(0.4f / spacing - 1e-4f)) + 1, ny = int(std::ceil(0.3f / spacing - 1e-4f)) + 1,
              nz = int(std::ceil(0.2f / spacing - 1e-4f)) + 1;
    const size_t expected = size_t(nx) * ny * nz - size_t(nx - 2) * (ny - 2) * (nz - 2);
    EXPECT_EQ(s.size(), expected);
    // Deterministic.
    const auto again = sampleBox(box({0, 0, 0}, {0.4f, 0.3f, 0.2f}), 0, 0, spacing, 0.f, 3);
    ASSERT_EQ(again.size(), s.size());
    for (size_t i = 0; i < s.size(); ++i) EXPECT_EQ(again[i].position.x, s[i].position.x);
}

TEST(BoxSampling, OffsetOpenFacesAnd2D) {
    BoundaryDesc b = box({0, 0, 0}, {1, 0, 0.5f});
    b.faces = {"-x", "+x", "-z"};
    const auto s = sampleBox(b, 0, 0, 0.1f, 0.05f, 2);
    for (const auto& p : s) {
        EXPECT_EQ(p.position.y, 0.f);
        EXPECT_LT(p.position.z, 0.5f + 0.05f + 1e-6f);
        // 0.05 behind the surface (outside the container).
        const bool onWall = std::fabs(p.position.x + 0.05f) < 1e-6f ||
                            std::fabs(p.position.x - 1.05f) < 1e-6f ||
                            std::fabs(p.position.z + 0.05f) < 1e-6f;
        EXPECT_TRUE(onWall);
    }
    std::set<int> ids;
    for (const auto& p : s) ids.insert(p.surfaceId);
    EXPECT_EQ(ids.size(), 3u);
}

TEST(Surface, SignedDistanceOfContainersAndObstacles) {
    Surface c;
    c.min = {0, 0, 0};
    c.max = {1, 1, 1};
    EXPECT_FLOAT_EQ(c.signedDistance({0.5f, 0.5f, 0.1f}), 0.1f);
    EXPECT_FLOAT_EQ(c.signedDistance({-0.2f, 0.5f, 0.5f}), -0.2f);
    c.faces = kFaceMinusX | kFacePlusX | kFaceMinusZ;  // open top and no y walls
    EXPECT_FLOAT_EQ(c.signedDistance({0.5f, 0.5f, 3.f}), 0.5f);
    Surface o = c;
    o.inside = 0;
    o.faces = 63;
    EXPECT_FLOAT_EQ(o.signedDistance({0.5f, 0.5f, 0.9f}), -0.1f);
    EXPECT_FLOAT_EQ(o.signedDistance({2.f, 0.5f, 0.5f}), 1.f);
    EXPECT_NEAR(o.signedDistance({2.f, 2.f, 0.5f}), std::sqrt(2.f), 1e-6f);
}

TEST(Akinci2012, RestDistanceAndFill) {
    // The initial fill keeps fluid away from where a first layer is compressed: for Akinci's
    // one-layer wall at 1.9 R_f spacing and support 2.4 s, the rest distance is about 2.46 R_f.
    const SceneDesc s = test::loadPreset("hydrostatic");
    Simulation sim(s, Backend::Cpu);
    const float rf = 0.5f * s.fluid.spacing;
    EXPECT_NEAR(sim.derived().fillClearance / rf, 2.46f, 0.05f);
    // The fill starts every wall-side row at 3 R_f: 60 x 30 lattice minus two side columns and
    // the bottom row.
    EXPECT_EQ(sim.fluidCount(), 58 * 29);
    EXPECT_EQ(sim.stats().penetrating, 0);
}

// The particles farther than the support from every sample skip the walk over the sample grid
// (Akinci2012Terms::farFromSamples): the terms with the clearance equal the walked ones bit for
// bit, at the evaluation positions and displaced by up to one smoothing length (the PCISPH
// prediction's reach), and the skip is taken by most of a dam break's particles.
TEST(Akinci2012, ClearanceSkipsOnlyWalksThatFindNoSample) {
    const SceneDesc s =
        test::loadPreset("dam_break", {"fluid.spacing=0.03", "boundary.akinci2012.viscosity=0.05"});
    Simulation sim(s, Backend::Cpu);
    for (int i = 0; i < 3; ++i) sim.step();
    const FluidView f = sim.fluidView();
    const BoundaryView wall = sim.boundaryView();
    std::vector<float> clearance(f.n);
    sampleClearance(Backend::Cpu, wall, f.xEval, f.n, sim.kernel().supportRadius, clearance.data());
    const CubicSpline& k = sim.kernel();
    Akinci2012Terms walked{wall, k, 1000.f, 0.05f, 20.f, 2.f};
    Akinci2012Terms skipping = walked;
    skipping.clearance = clearance.data();
    skipping.xEval = f.xEval;
    int skipped = 0, differing = 0;
    std::srand(7);
    for (int i = 0; i < f.n; ++i)
        for (int trial = 0; trial < 3; ++trial) {
            Vec3 x = xyz(f.xEval[i]);
            if (trial > 0) {
                const Vec3 dir{std::rand() / float(RAND_MAX) - 0.5f, std::rand() / float(RAND_MAX) - 0.5f,
                               std::rand() / float(RAND_MAX) - 0.5f};
                x += dir * (trial * k.smoothingLength / (length(dir) + 1e-6f) / 2.f);
            }
            skipped += skipping.farFromSamples(i, x);
            const float a = walked.density(i, x, 1.f, f.xEval), b = skipping.density(i, x, 1.f, f.xEval);
            const Vec3 pa = walked.pressureAccel(i, x, 500.f, 1000.f, nullptr),
                       pb = skipping.pressureAccel(i, x, 500.f, 1000.f, nullptr);
            const Vec3 va = walked.viscosityAccel(i, x, Vec3{0.1f, 0.f, -0.3f}, 1000.f),
                       vb = skipping.viscosityAccel(i, x, Vec3{0.1f, 0.f, -0.3f}, 1000.f);
            differing += std::memcmp(&a, &b, sizeof a) != 0 || std::memcmp(&pa, &pb, sizeof pa) != 0 ||
                         std::memcmp(&va, &vb, sizeof va) != 0;
        }
    EXPECT_EQ(differing, 0);
    EXPECT_GT(skipped, f.n);  // of 3 n evaluations: most particles are away from the walls
}

// The clearance's shortcut (every boundary a box, samples on or behind its faces): a particle
// farther from the surfaces than the walk's certified radius gets that radius without walking.
// The clearances equal the walked ones bit for bit, in a dam break after the wave has set off
// (3-D and 2-D, with a moving box: the wave maker's piston), and most particles take it; so do
// those of the selection's two passes.
TEST(Akinci2012, ClearanceShortcutEqualsTheWalk) {
    for (const char* preset : {"dam_break", "martin_moyce", "wave_maker"}) {
        const SceneDesc s = test::loadPreset(preset, {"boundary.method=akinci2012"});
        Simulation sim(s, Backend::Cpu);
        for (int i = 0; i < 20; ++i) sim.step();
        const FluidView f = sim.fluidView();
        const BoundaryView wall = sim.boundaryView();
        std::vector<float> walked(f.n), shortcut(f.n);
        sampleClearance(Backend::Cpu, wall, f.xEval, f.n, sim.kernel().supportRadius, walked.data(), false);
        sampleClearance(Backend::Cpu, wall, f.xEval, f.n, sim.kernel().supportRadius, shortcut.data(), true);
        EXPECT_EQ(0, std::memcmp(walked.data(), shortcut.data(), walked.size() * sizeof(float))) << preset;
        // With a selection (the step's wall selection on): the surfaces' test, then the walk over
        // the selected particles, with and without the shortcut.
        for (const bool onSurfaces : {true, false}) {
            IndexSelection near(Backend::Cpu);
            std::vector<float> split(f.n, 0.f);
            sampleClearance(Backend::Cpu, wall, f.xEval, f.n, sim.kernel().supportRadius, split.data(), onSurfaces, &near);
            EXPECT_EQ(0, std::memcmp(walked.data(), split.data(), walked.size() * sizeof(float)))
                << preset << (onSurfaces ? ", selected near the surfaces" : ", all selected");
            EXPECT_EQ(near.count() < f.n, onSurfaces) << preset;
        }
        const float certified = *std::max_element(walked.begin(), walked.end());
        long atCertified = 0;
        for (float c : walked) atCertified += c == certified;
        EXPECT_GT(atCertified, f.n / 2) << preset;  // the particles the shortcut serves
    }
}

}  // namespace

// The walls as particles (plane_fit.h): on every face of a sampled box the W-weighted fit is the
// face's plane, in 2-D and 3-D, in the middle of a face, at an edge (two planes, orthogonal) and in
// a 3-D corner (three).
TEST(PlaneFit, SamplesOfABoxFitItsFacePlanes) {
    for (int dim : {2, 3}) {
        SCOPED_TRACE(std::to_string(dim) + "-D");
        const SceneDesc scene = test::loadPreset(dim == 2 ? "hydrostatic" : "hydrostatic_3d",
                                                 {"boundary.method=oger2006", "boundary.oger2006.planes=samples",
                                                  "fluid.spacing=0.0075"});
        Simulation sim(scene, Backend::Cpu);
        const BoundaryView wall = sim.boundaryView();
        const CubicSpline& k = sim.kernel();
        const Box box = scene.boundaries[0].box;
        const float dp = scene.fluid.spacing, yc = dim == 3 ? 0.5f * (box.min.y + box.max.y) : 0.f;
        for (float z = 0.3f * dp; z < 0.3f; z += 0.37f * dp) {
            for (float x : {box.min.x + 0.5f * dp, box.min.x + 0.1f * dp, 0.3f, box.max.x - 0.5f * dp,
                            box.max.x - 0.1f * dp}) {
                const Vec3 p{x, yc, z};
                const FittedPlanes f = fitPlanes(wall, k, p, dim == 2);
                const int expected = (x < 0.1f || x > 0.5f ? 1 : 0) + (z < k.supportRadius ? 1 : 0);
                ASSERT_EQ(f.count, expected) << "at " << x << ", " << z;
                for (int a = 0; a < f.count; ++a) {
                    const Vec3 n = xyz(f.plane[a]);
                    const float phi = dot(n, p) - f.plane[a].w;  // distance from the fitted plane
                    const float exact = std::fabs(n.z) > 0.5f ? z - box.min.z
                                        : n.x > 0.f         ? x - box.min.x
                                                            : box.max.x - x;
                    // At the edge of the support a face may have one sample within reach, and
                    // its plane is then the direction to it (the spec's rule): no ghost of it
                    // lies within the support. Checked where the face is nearer than 0.8 r_s.
                    if (exact > 0.8f * k.supportRadius) continue;
                    EXPECT_NEAR(phi, exact, 1e-4f * dp) << "at " << x << ", " << z << " plane " << a;
                    EXPECT_NEAR(std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z), 1.f, 1e-5f)
                        << "not axis-aligned at " << x << ", " << z;
                }
            }
        }
    }
}

// The images of a fluid wedge cover the solid around its corner once: at a right angle (a box
// edge, with the corner image), at the 135 degree toe of a ramp on a floor (where the two
// reflections overlap behind both planes, and the overlap is split at the bisector) and at 45
// degrees (single images only: they leave holes, but never count a point twice). The fluid is a
// fine lattice; each window of the solid holds its images, against the lattice's own count.
TEST(GhostFluid, ImagesCoverTheSolidAroundACornerOnce) {
    const float h = 0.01f, R = 1.f, window = 0.1f;
    for (float fluidAngle : {90.f, 135.f, 45.f}) {
        const float theta = (180.f - fluidAngle) * 3.14159265f / 180.f;  // the second wall's ray
        WallPlanes w;
        w.addPlane(Vec3{0, 0, 1}, 0.f, Vec3{}, false);                            // the floor
        w.addPlane(Vec3{-std::sin(theta), 0, std::cos(theta)}, 0.f, Vec3{}, true);  // the ramp
        const int all = (1 << w.count) - 1, skew = w.skewPlanes();
        EXPECT_EQ(skew != 0, fluidAngle != 90.f);
        std::map<std::pair<int, int>, int> images;  // per window (x, z) index
        auto cell = [&](Vec3 g) {
            return std::make_pair(int(std::floor(g.x / window)), int(std::floor(g.z / window)));
        };
        for (float x = -R; x < R; x += h)
            for (float z = -R; z < R; z += h) {
                const Vec3 y{x + 0.37f * h, 0.f, z + 0.61f * h};  // off the planes
                if (length2(y) > R * R || !w.inFront(y, all)) continue;  // the fluid wedge
                for (int mask = 1; mask <= all; ++mask) {
                    Vec3 g;
                    if (!w.orthogonal(mask) || !imageOf(w, y, mask, skew, g)) continue;
                    if (w.inFront(g, all)) ADD_FAILURE() << "an image in the fluid at " << g.x << ", " << g.z;
                    ++images[cell(g)];
                }
            }
        const float perWindow = (window / h) * (window / h);
        int solidWindows = 0, covered = 0;
        for (int i = -5; i < 5; ++i)
            for (int k = -5; k < 5; ++k) {
                bool solid = true, inside = true;  // the window wholly behind a wall and within R / 2
                for (int a = 0; a <= 4; ++a)
                    for (int b = 0; b <= 4; ++b) {
                        const Vec3 c{(i + 0.25f * a) * window, 0.f, (k + 0.25f * b) * window};
                        solid = solid && !w.inFront(c, all);
                        inside = inside && length(c) < 0.5f * R;
                    }
                if (!solid || !inside) continue;
                ++solidWindows;
                const float coverage = images[{i, k}] / perWindow;
                EXPECT_LT(coverage, 1.1f) << fluidAngle << " degrees: counted " << coverage << " times at "
                                          << (i + 0.5f) * window << ", " << (k + 0.5f) * window;
                if (fluidAngle != 45.f) {
                    EXPECT_GT(coverage, 0.9f) << fluidAngle << " degrees: a hole (" << coverage << ") at "
                                              << (i + 0.5f) * window << ", " << (k + 0.5f) * window;
                }
                if (coverage > 0.9f) ++covered;
            }
        EXPECT_GT(solidWindows, 20) << fluidAngle;
        EXPECT_GT(covered, 0) << fluidAngle;
    }
}

// The ghost fluid mirrored across the planes fitted to the samples is the one mirrored across the
// exact planes, particle by particle, in a resting 2-D tank (Oger 2006's density terms), at every
// step checked (ORILLA_FIT_STEPS, ORILLA_FIT_SET="k=v ..." for a diagnosis).
TEST(PlaneFit, GhostsOfTheFittedPlanesAreTheExactOnes) {
    std::vector<std::string> o = {"boundary.method=oger2006", "fluid.spacing=0.0075"};
    for (const std::string& kv : test::overridesFromEnv("ORILLA_FIT_SET")) o.push_back(kv);
    const SceneDesc scene = test::loadPreset("hydrostatic", o);
    Simulation sim(scene, Backend::Cpu);  // the exact planes' run, whose states are checked
    // The same samples with their surface ids, which fitPlanes reads (kept where the scene fits
    // planes to the samples: fitsPlanesToSamples).
    SceneDesc fitScene = scene;
    fitScene.boundary.oger2006.planes = WallGeometry::Samples;
    const Simulation withIds(fitScene, Backend::Cpu);
    const BoundaryView samples = withIds.boundaryView();
    ASSERT_EQ(samples.n, sim.boundaryView().n);
    ASSERT_EQ(0, std::memcmp(samples.x, sim.boundaryView().x, sizeof(Vec4) * samples.n));
    const long steps = std::getenv("ORILLA_FIT_STEPS") ? std::atol(std::getenv("ORILLA_FIT_STEPS")) : 20;
    const CubicSpline& k = sim.kernel();
    const float far = k.supportRadius;
    int near = 0;
    for (long step = 0; step < steps; ++step) {
        sim.step();
        const FluidView f = sim.fluidView();
        const BoundaryView wall = sim.boundaryView();
        std::vector<Vec4> plane(f.n);
        std::vector<int> obstacle(f.n);
        std::vector<FittedPlanes> fitted(f.n);
        for (int i = 0; i < f.n; ++i) {
            plane[i] = wall.surfaces.nearestPlaneAndObstacle(xyz(f.xEval[i]), 1e-3f * far, true, far, &obstacle[i]);
            fitted[i] = fitPlanes(samples, k, xyz(f.xEval[i]), true);
        }
        GhostFluid exact = GhostFluid::make(wall.surfaces, sim.fluidGrid(), f, storedPlanes(plane, k), obstacle.data(),
                                            scene.fluid.restDensity, Vec3{0, 0, -9.81f}, k, true);
        GhostFluid fit = exact;
        fit.fitted = fitted.data();
        near = 0;
        for (int i = 0; i < f.n; ++i) {
            const Vec3 x = xyz(f.xEval[i]);
            const float a = exact.density(i, x, f.xEval), b = fit.density(i, x, f.xEval);
            if (a > 0.f) ++near;
            ASSERT_LT(std::fabs(a - b), 1e-3f * scene.fluid.restDensity)
                << "step " << sim.stepIndex() << " at " << x.x << ", " << x.z << ": exact " << a << ", fitted "
                << b << " (" << fitted[i].count << " fitted planes, the first " << fitted[i].plane[0].x << " "
                << fitted[i].plane[0].y << " " << fitted[i].plane[0].z << " " << fitted[i].plane[0].w << ")";
        }
    }
    EXPECT_GT(near, 100);
}

// The ghost fluid compiled for container boxes (WallShapes::ContainerBoxes: no obstacle planes,
// no solid test, no fitted planes) sums what the general one sums, bit for bit, particle by
// particle, in the 3-D dam break's tank once the wave has reached the far wall and the corners,
// with the planes stored per particle or evaluated where read (NearestPlanes: the models' form in
// container boxes); and the models take that form only where every wall is a container box.
TEST(GhostFluid, ContainerBoxesFormSumsAsTheGeneralOne) {
    const SceneDesc scene = test::loadPreset(
        "dam_break", {"boundary.method=perea_cordero", "fluid.spacing=0.03", "time.duration=0.6"});
    ASSERT_TRUE(wallsAreContainerBoxes(scene));
    EXPECT_FALSE(wallsAreContainerBoxes(test::loadPreset("mesh_obstacles")));
    Simulation sim(scene, Backend::Cpu);
    const CubicSpline& k = sim.kernel();
    int withGhosts = 0, inCorners = 0;
    for (int step = 0; step < 120; ++step) {
        sim.step();
        if (step % 30 != 29) continue;
        const FluidView f = sim.fluidView();
        const BoundaryView wall = sim.boundaryView();
        const PlanesAtEval near = nearestPlanes(sim, false);
        const auto general =
            GhostFluid::make(wall.surfaces, sim.fluidGrid(), f, storedPlanes(near.plane, k),
                             near.obstacle.data(), scene.fluid.restDensity, Vec3{0, 0, -9.81f}, k, false);
        const auto boxes = GhostFluidOf<WallShapes::ContainerBoxes>::make(
            wall.surfaces, sim.fluidGrid(), f, storedPlanes(near.plane, k), near.obstacle.data(),
            scene.fluid.restDensity, Vec3{0, 0, -9.81f}, k, false);
        // The models' form in container boxes: a byte a particle (a surface within the support),
        // the planes evaluated where read.
        const float far = k.supportRadius;
        std::vector<unsigned char> nearSurface(f.n);
        for (int i = 0; i < f.n; ++i) nearSurface[i] = wall.surfaces.signedDistance(xyz(f.xEval[i])) < far;
        const auto evaluated = GhostFluidOf<WallShapes::ContainerBoxes>::make(
            wall.surfaces, sim.fluidGrid(), f,
            NearestPlanes::make(nullptr, nearSurface.data(), wall.surfaces, far, false), nullptr,
            scene.fluid.restDensity, Vec3{0, 0, -9.81f}, k, false);
        for (int i = 0; i < f.n; ++i) {
            const Vec3 x = xyz(f.xEval[i]);
            const float a = general.density(i, x, f.xEval), b = boxes.density(i, x, f.xEval);
            ASSERT_EQ(a, b) << "step " << step << ", particle " << i;
            ASSERT_EQ(a, evaluated.density(i, x, f.xEval)) << "step " << step << ", particle " << i;
            const Vec4 stored = near.plane[i], eval = evaluated.plane.at(i, x);
            ASSERT_TRUE(stored.x == eval.x && stored.y == eval.y && stored.z == eval.z && stored.w == eval.w)
                << "step " << step << ", particle " << i;
            ASSERT_EQ(stored.w, evaluated.plane.distance(i, x)) << "step " << step << ", particle " << i;
            ASSERT_EQ(evaluated.noPlanesNear(i), boxes.noPlanesNear(i)) << "step " << step << ", particle " << i;
            const Vec3 pa = general.pressureAccel(i, x, f.p[i], f.rho[i], f.rho);
            const Vec3 pb = boxes.pressureAccel(i, x, f.p[i], f.rho[i], f.rho);
            const Vec3 pe = evaluated.pressureAccel(i, x, f.p[i], f.rho[i], f.rho);
            ASSERT_TRUE(pa.x == pb.x && pa.y == pb.y && pa.z == pb.z && pa.x == pe.x && pa.y == pe.y && pa.z == pe.z)
                << "step " << step << ", particle " << i;
            if (a > 0.f) ++withGhosts;
            if (general.planesNear(i).count >= 2) ++inCorners;
        }
    }
    EXPECT_GT(withGhosts, 1000);
    EXPECT_GT(inCorners, 100);
}

// The lanes that share a wall kernel's walk (sim/core/lanes.h): on the CPU every candidate is
// visited once and adds into the slot of the lane that visits it on CUDA. Checked here around a
// floating mesh sphere and in the corners of its tank (the general ghost form, with its solid
// test): the slots take every ghost (j, image) and every boundary sample once, within the lane
// count; with one lane the sums are the serial ones bit for bit (search.wall_lanes = 1 keeps the
// single-thread results); with more they add up to the serial sums to rounding. That CUDA's
// shuffles give the same bits as the CPU's slots is Parity.WallLanesAddAsTheCpuBitForBit's.
// A floating mesh sphere in its tank under Perea-Cordero after 5 steps, and the ghost fluid of its
// evaluation state in the general form (obstacles' tangent planes, the solid test, the tank's
// edges and corners).
struct SphereTankGhosts {
    SceneDesc scene = test::loadPreset("floating_sphere_3d", {"boundary.method=perea_cordero"});
    Simulation sim{scene, Backend::Cpu};
    PlanesAtEval near;
    GhostFluid ghosts;
    SphereTankGhosts() {
        for (int step = 0; step < 5; ++step) sim.step();
        near = nearestPlanes(sim, false);
        ghosts = GhostFluid::make(sim.boundaryView().surfaces, sim.fluidGrid(), sim.fluidView(),
                                  storedPlanes(near.plane, sim.kernel()), near.obstacle.data(),
                                  scene.fluid.restDensity, Vec3{0, 0, -9.81f}, sim.kernel(), false);
    }
};

// Terms::kWallFreeAtEveryPosition, the promise on which PCISPH corrects a wall-free particle in
// the fluid's kernel (sim/solver/pcisph.cpp): a particle without a wall term at xEval has none at
// any position the step may take it to, so density(i, x, s) is s bit for bit. Akinci's test is of
// the position and makes no such promise: some of its particles free at xEval reach a sample
// within a support of it.
TEST(BoundaryTerms, WallFreeAtEvalHoldsAtEveryPositionWhereTheyPromiseIt) {
    for (const char* method : {"perea_cordero", "oger2006", "becker2009", "akinci2012"}) {
        SCOPED_TRACE(method);
        Simulation sim(
            test::loadPreset("dam_break", {"fluid.spacing=0.04", std::string("boundary.method=") + method}),
            Backend::Cpu);
        for (int step = 0; step < 10; ++step) sim.step();
        const FluidView f = sim.fluidView();
        const float h = sim.kernel().supportRadius;
        const Vec3 reach[] = {{h, 0, 0}, {-h, 0, 0}, {0, h, 0}, {0, -h, 0}, {0, 0, h}, {0, 0, -h}};
        std::visit(
            [&](const auto& terms) {
                using Terms = std::decay_t<decltype(terms)>;
                int free = 0, reaching = 0;
                for (int i = 0; i < f.n; ++i) {
                    if (!terms.wallFreeAtEval(i)) continue;
                    ++free;
                    const float share = 1000.f + 1e-3f * float(i % 977);
                    for (const Vec3& d : reach) {
                        const float rho = terms.density(i, xyz(f.xEval[i]) + d, share, f.xEval);
                        if (Terms::kWallFreeAtEveryPosition)
                            ASSERT_EQ(rho, share) << "particle " << i;
                        else
                            reaching += rho != share;
                    }
                }
                EXPECT_GT(free, f.n / 4) << "most of the tank is away from the walls";
                if (!Terms::kWallFreeAtEveryPosition) EXPECT_GT(reaching, 0);
            },
            sim.boundaryTerms());
    }
}

TEST(Lanes, SlotsShareTheWalkAndAddUpToTheSerialSum) {
    SphereTankGhosts tank;
    const CubicSpline& k = tank.sim.kernel();
    const FluidView f = tank.sim.fluidView();
    const BoundaryView wall = tank.sim.boundaryView();
    const std::vector<int>& obstacle = tank.near.obstacle;
    const GhostFluid& ghosts = tank.ghosts;
    int walked = 0, nearObstacles = 0;
    for (int i = 0; i < f.n; i += 7) {
        const Vec3 x = xyz(f.xEval[i]);
        std::multiset<std::pair<int, int>> serialGhosts;
        float serialDensity = 0;
        ghosts.forEachGhost(i, x, f.xEval, [&](Vec3, int j, float r2, const WallPlanes&, int mask, int slot) {
            serialGhosts.insert({j, mask});
            serialDensity += k.W(sqrtf(r2));
            ASSERT_EQ(slot, 0);
        });
        std::multiset<int> serialSamples;
        wall.grid.forEachNeighbor(x, k.supportRadius2, [&](int s, Vec3, float) { serialSamples.insert(s); });
        if (serialGhosts.empty() && serialSamples.empty()) continue;
        ++walked;
        if (obstacle[i] >= 0) ++nearObstacles;
        ASSERT_EQ(ghosts.density(i, x, f.xEval, Lanes{0, 1}), ghosts.mass * serialDensity)
            << "particle " << i;
        const float density = ghosts.density(i, x, f.xEval);
        const Vec3 accel = ghosts.pressureAccel(i, x, f.p[i], f.rho[i], f.rho);
        for (int count : {2, 4, 32}) {
            const Lanes lanes{0, count};
            std::multiset<std::pair<int, int>> slotGhosts;
            std::multiset<int> slotSamples;
            ghosts.forEachGhost(
                i, x, f.xEval,
                [&](Vec3, int j, float, const WallPlanes&, int mask, int slot) {
                    ASSERT_TRUE(slot >= 0 && slot < count);
                    slotGhosts.insert({j, mask});
                },
                lanes);
            wall.grid.forEachNeighborOnLanes(x, k.supportRadius2, lanes, [&](int s, Vec3, float, int slot) {
                ASSERT_TRUE(slot >= 0 && slot < count);
                slotSamples.insert(s);
            });
            ASSERT_EQ(slotGhosts, serialGhosts) << "particle " << i << ", " << count << " lanes";
            ASSERT_EQ(slotSamples, serialSamples) << "particle " << i << ", " << count << " lanes";
            EXPECT_NEAR(ghosts.density(i, x, f.xEval, lanes), density, 1e-5f * density + 1e-9f)
                << "particle " << i;
            const Vec3 a = ghosts.pressureAccel(i, x, f.p[i], f.rho[i], f.rho, lanes);
            const float scale =
                1e-5f * (std::fabs(accel.x) + std::fabs(accel.y) + std::fabs(accel.z)) + 1e-9f;
            EXPECT_NEAR(a.x, accel.x, scale) << "particle " << i;
            EXPECT_NEAR(a.y, accel.y, scale) << "particle " << i;
            EXPECT_NEAR(a.z, accel.z, scale) << "particle " << i;
        }
    }
    EXPECT_GT(walked, 100);
    EXPECT_GT(nearObstacles, 10);
}

// The ghost list (GhostListView, search.neighbour_list): recorded by a walk at the evaluation
// positions, read back it gives every sum of the walk bit for bit, lane by lane, where a lane's
// ghosts fit and where they do not (that lane walks); at other positions (the PCISPH prediction,
// search.list_predicted_density) it holds the ghosts within the support at xEval, and a walk under
// the same rule gives the same bits, so the result does not depend on where the list has room.
// Those differ from the plain walk at the prediction only by the ghosts that enter the support,
// whose kernel is near its edge. Around a floating mesh sphere in a tank (the general form:
// obstacles' tangent planes, the solid test, the tank's edges and corners).
TEST(GhostFluid, TheListHoldsTheWalksGhosts) {
    SphereTankGhosts tank;
    const SceneDesc& scene = tank.scene;
    const CubicSpline& k = tank.sim.kernel();
    const FluidView f = tank.sim.fluidView();
    const GhostFluid& walk = tank.ghosts;
    // A displaced copy of the positions (up to 0.3 spacings a coordinate, fixed pseudo-random),
    // as a prediction would be.
    const float spacing = scene.fluid.spacing;
    std::vector<Vec4> moved(f.xEval, f.xEval + f.n);
    unsigned seed = 12345u;
    auto jitter = [&] {
        seed = seed * 1664525u + 1013904223u;
        return (float(seed >> 8) / float(1u << 24) - 0.5f) * 0.6f * spacing;
    };
    for (Vec4& q : moved) q = Vec4{q.x + jitter(), q.y + jitter(), q.z + jitter(), q.w};
    const Vec4* at = moved.data();
    auto same = [](Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; };
    for (int lanes : {1, 4}) {
        // Room for 2 ghosts a lane: most of the near-wall lanes hold more and walk.
        for (int perStream : {2, 64}) {
            GhostList list(Backend::Cpu);
            list.reserve(f.n, lanes, perStream);
            GhostListView view = list.view(true, true);
            auto listed = walk;
            listed.list = view;
            for (int i = 0; i < f.n; ++i) listed.density(i, xyz(f.xEval[i]), f.xEval, Lanes{0, lanes, 1u, i});
            listed.list.record = false;
            auto evalRule = walk;  // no storage, the prediction's rule
            evalRule.list.atPrediction = true;
            int stored = 0, overflowing = 0, dropped = 0, cornerImages = 0;
            for (int i = 0; i < f.n; ++i) {
                const Lanes l{0, lanes, 1u, i};
                const Vec3 x = xyz(f.xEval[i]), xp = xyz(at[i]);
                for (int s = 0; s < lanes; ++s) {
                    const int c = view.count[view.stream(l, s)];
                    if (c > 0) (c > perStream ? overflowing : stored) += 1;
                    // Each entry decodes to a fluid particle and a mask of the particle's planes
                    // (a corner's masks 4-7 set the entry's top bit).
                    for (int e = 0; c <= perStream && e < c; ++e) {
                        const unsigned code = static_cast<unsigned>(view.at(view.stream(l, s), e));
                        const int mask = static_cast<int>(code >> GhostListView::kMaskShift);
                        ASSERT_LT(int(code & GhostListView::kIndexMask), f.n);
                        ASSERT_TRUE(mask >= 1 && mask < (1 << walk.planesNear(i).count)) << "particle " << i;
                        cornerImages += mask >= 4;
                    }
                }
                ASSERT_EQ(listed.density(i, x, f.xEval, l), walk.density(i, x, f.xEval, l)) << "particle " << i;
                ASSERT_TRUE(same(listed.pressureAccel(i, x, f.p[i], f.rho[i], f.rho, l),
                                 walk.pressureAccel(i, x, f.p[i], f.rho[i], f.rho, l)))
                    << "particle " << i;
                const float predicted = listed.density(i, xp, at, l);
                ASSERT_EQ(predicted, evalRule.density(i, xp, at, l)) << "particle " << i;
                // The plain walk at the prediction: the same ghosts and those entering the support.
                std::multiset<std::pair<int, int>> kept, all;
                float enteringMax = 0;
                evalRule.forEachGhost(i, xp, at, [&](Vec3, int j, float, const WallPlanes&, int mask, int) {
                    kept.insert({j, mask});
                });
                walk.forEachGhost(i, xp, at, [&](Vec3, int j, float r2, const WallPlanes&, int mask, int) {
                    all.insert({j, mask});
                    if (!kept.count({j, mask})) enteringMax = std::max(enteringMax, std::sqrt(r2));
                });
                ASSERT_TRUE(std::includes(all.begin(), all.end(), kept.begin(), kept.end())) << "particle " << i;
                if (all.size() > kept.size()) {
                    ++dropped;
                    // Each moved by at most 0.3 sqrt(3) spacings: a dropped ghost lies beyond the
                    // support less than twice that.
                    ASSERT_GT(std::sqrt(k.supportRadius2) - enteringMax, 0.f);
                    ASSERT_LT(std::sqrt(k.supportRadius2) - enteringMax, 1.04f * spacing) << "particle " << i;
                }
            }
            std::printf("%d lanes, %d ghosts a lane: %d lanes stored, %d walked, %d particles dropped ghosts\n",
                        lanes, perStream, stored, overflowing, dropped);
            EXPECT_GT(stored, 20) << lanes << " lanes, " << perStream << " a lane";
            if (perStream == 2) EXPECT_GT(overflowing, 100) << lanes << " lanes";
            if (perStream == 64) EXPECT_EQ(overflowing, 0) << lanes << " lanes";
            if (perStream == 64) EXPECT_GT(cornerImages, 10) << lanes << " lanes";
            EXPECT_GT(dropped, 100) << "no ghost entered the support: the prediction's rule is not exercised";
        }
    }
}

// The boundary samples' own grid (search.boundary_cell_size). The clearance walks a box of 1.5
// supports, so on every cell size it is the brute-force nearest sample capped at that radius, the
// same floats: at the particles of a running dam break and at points beyond the domain (clamped
// into the border cells).
TEST(Akinci2012, ClearanceIsTheNearestSampleOnEveryBoundaryCellSize) {
    for (const char* preset : {"dam_break", "martin_moyce"}) {
        const auto scene = [&](const char* cells) {
            return test::loadPreset(preset, {"boundary.method=akinci2012", std::string("search.boundary_cell_size=") + cells});
        };
        Simulation run(scene("half_support"), Backend::Cpu);
        for (int i = 0; i < 20; ++i) run.step();  // the wave set off: particles at every distance
        const FluidView f = run.fluidView();
        const float support = run.kernel().supportRadius, certified = 1.5f * support;
        std::vector<Vec4> points(f.xEval, f.xEval + f.n);
        const Box& dom = run.derived().domain;
        const bool flat = run.scene().dimension == 2;
        for (int k = 0; k < 50; ++k) {  // beyond the domain, near its faces and corners
            const float t = k / 49.f;
            points.push_back(Vec4{dom.min.x - 0.3f * support * (k % 3), flat ? 0.f : dom.min.y + t * (dom.max.y - dom.min.y),
                                  dom.min.z + t * (dom.max.z - dom.min.z), 0.f});
            points.push_back(Vec4{dom.max.x + 0.7f * support * (k % 4), flat ? 0.f : dom.max.y + 0.2f * support,
                                  dom.min.z - 0.5f * support * (k % 2), 0.f});
        }
        const int n = static_cast<int>(points.size());
        const BoundaryView samples = run.boundaryView();
        std::vector<float> brute(n);
        for (int i = 0; i < n; ++i) {
            float nearest2 = certified * certified;
            for (int k = 0; k < samples.n; ++k)
                nearest2 = std::fmin(nearest2, length2(xyz(points[i]) - xyz(samples.x[k])));
            brute[i] = std::sqrt(nearest2);
        }
        for (const char* cells : {"half_support", "support", "double_support"}) {
            Simulation sim(scene(cells), Backend::Cpu);
            std::vector<float> walked(n);
            sampleClearance(Backend::Cpu, sim.boundaryView(), points.data(), n, support, walked.data());
            EXPECT_EQ(0, std::memcmp(brute.data(), walked.data(), n * sizeof(float))) << preset << ", " << cells;
        }
        long near = 0;
        for (float c : brute) near += c < certified;
        EXPECT_GT(near, n / 20) << preset;  // the walls' neighbourhood is in the sample
    }
}

// What the boundary's own grid saves: exactly the difference of the two tables of cell ranges (a
// row's start and a 16-bit offset a cell), the samples and their other arrays being the same.
TEST(BoundarySet, SupportCellsSaveTheHalfSupportTablesBytes) {
    const auto boundaryBytes = [](const char* cells) {
        const SceneDesc s = test::loadPreset("dam_break", {std::string("search.boundary_cell_size=") + cells});
        for (const auto& [name, bytes] : Simulation(s, Backend::Cpu).memoryBreakdown())
            if (name == "boundary") return bytes;
        return size_t(0);
    };
    const SceneDesc s = test::loadPreset("dam_break", {});
    const Simulation sim(s, Backend::Cpu);
    const auto tableBytes = [&](GridGeometry::CellSize cells) {
        const Box& dom = sim.derived().domain;
        const GridGeometry g = GridGeometry::make(dom.min, dom.max, sim.kernel().supportRadius, 3, cells);
        return (size_t(g.ny) * g.nz + 1) * sizeof(int) + size_t(g.ny) * g.nz * (g.nx + 1) * sizeof(uint16_t);
    };
    const size_t half = boundaryBytes("half_support"), whole = boundaryBytes("support");
    EXPECT_EQ(half - whole, tableBytes(GridGeometry::CellSize::HalfSupport) - tableBytes(GridGeometry::CellSize::Support));
    EXPECT_EQ(whole, boundaryBytes("auto"));
    EXPECT_LT(whole, half * 0.8);  // the table was about half of the boundary's memory
}

// Another cell size sums each particle's samples in another order: the same terms to rounding.
// Every model's 3-D hydrostatic tank after 30 steps: positions within 1e-4 spacings of each other
// (measured: Akinci 6e-6, the others 0).
TEST(BoundarySet, EveryModelAgreesOnEitherBoundaryCellSizeToRounding) {
    for (const char* method : {"perea_cordero", "akinci2012", "oger2006", "becker2009"}) {
        std::vector<Vec4> x[2];
        float spacing = 0;
        int which = 0;
        for (const char* cells : {"half_support", "support"}) {
            const SceneDesc s = test::loadPreset(
                "hydrostatic_3d", {std::string("boundary.method=") + method, std::string("search.boundary_cell_size=") + cells});
            Simulation sim(s, Backend::Cpu);
            for (int i = 0; i < 30; ++i) sim.step();
            SimState st = sim.state();
            // The fluid's order is the sort's: compare by particle id.
            std::vector<Vec4> byId(st.x.size());
            for (size_t i = 0; i < st.x.size(); ++i) byId[st.id[i]] = st.x[i];
            x[which++] = byId;
            spacing = s.fluid.spacing;
        }
        ASSERT_EQ(x[0].size(), x[1].size()) << method;
        double worst = 0;
        for (size_t i = 0; i < x[0].size(); ++i) worst = std::max(worst, double(length(xyz(x[0][i]) - xyz(x[1][i]))));
        EXPECT_LT(worst, 1e-4 * spacing) << method;
        std::printf("%s: the positions differ by at most %.3g spacings\n", method, worst / spacing);
    }
}
