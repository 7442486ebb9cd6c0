// Boundaries drawn as their triangles (docs/rendering.md, "Boundaries"): the box and mesh
// triangles the simulation hands the renderer, the depth test between walls and sphere impostors
// against the ray-plane and ray-sphere intersections, a posed mesh's silhouette against its
// projected triangles, a closed tank that never hides its fluid and glass that shows it, and
// `orilla render` of a turning paddle at several times, direct and from a run's snapshots.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "render/camera.h"
#include "render/egl_context.h"
#include "render/image.h"
#include "render/renderer.h"
#include "sim/boundary/boundary_triangles.h"
#include "sim/boundary/rigid_motion.h"
#include "sim/core/backend.h"
#include "sim/scene.h"
#include "tests/support/render_support.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;
using namespace orilla::render;

namespace {

using test::context;

// The orbit camera of a test: about `target` at `distance`, azimuth and elevation in degrees.
Camera orbitCamera(float aspect, Vec3 target, float distance, float azimuth, float elevation) {
    CameraDesc desc;
    desc.target = target;
    desc.distance = distance;
    desc.azimuth = azimuth;
    desc.elevation = elevation;
    return Camera::orbit(desc, aspect);
}

using Particles = test::HostParticles;

// The eye ray through the centre of pixel (px, py) (origin top left), unit length.
Vec3 eyeRay(const Camera& c, int w, int h, int px, int py) {
    const Vec3 f = (c.target - c.eye) / length(c.target - c.eye);
    const Vec3 s = cross(f, c.up) / length(cross(f, c.up));
    const Vec3 u = cross(s, f);
    const float t = std::tan(0.5f * c.fovY);
    const float ndcX = (px + 0.5f) / w * 2.f - 1.f, ndcY = 1.f - (py + 0.5f) / h * 2.f;
    const Vec3 d = f + s * (ndcX * t * c.aspect) + u * (ndcY * t);
    return d / length(d);
}

SceneDesc tankScene(std::vector<std::string> faces) {
    SceneDesc s;
    BoundaryDesc tank;
    tank.box = Box{makeVec3(0.f, 0.f, 0.f), makeVec3(1.f, 0.4f, 0.6f)};
    tank.faces = std::move(faces);
    s.boundaries.push_back(tank);
    return s;
}

bool onBackground(const uint8_t* p, const Image& ref) {
    const uint8_t* b = ref.pixel(0, 0);
    return p[0] == b[0] && p[1] == b[1] && p[2] == b[2];
}

}  // namespace

// A box's triangles are the faces that are walls, wound outwards with their outward normals: an
// open-top tank has no lid, an obstacle all six faces; a 2-D tank's walls are bands in the plane
// on the solid side.
TEST(Render, BoxTrianglesAreItsWallFaces) {
    const SceneDesc open = tankScene({"-x", "+x", "-y", "+y", "-z"});
    const BoundaryTriangles t = boundaryTriangles(open, 0);
    ASSERT_EQ(t.indices.size(), 5u * 6u);
    EXPECT_TRUE(t.fluidInside);
    EXPECT_FALSE(t.twoSided);
    const Vec3 centre = makeVec3(0.5f, 0.2f, 0.3f);
    for (size_t i = 0; i < t.indices.size(); i += 3) {
        const Vec3 a = t.positions[t.indices[i]], b = t.positions[t.indices[i + 1]],
                   c = t.positions[t.indices[i + 2]];
        const Vec3 n = cross(b - a, c - a);
        const Vec3 mid = (a + b + c) / 3.f;
        EXPECT_GT(dot(n, mid - centre), 0.f) << "triangle " << i / 3 << " is wound inwards";
        EXPECT_NEAR(dot(n / length(n), t.normals[t.indices[i]]), 1.f, 1e-6f);
        EXPECT_FALSE(a.z == 0.6f && b.z == 0.6f && c.z == 0.6f) << "a lid on an open tank";
    }
    SceneDesc obstacle = open;
    obstacle.boundaries[0].orientation = Orientation::Outside;
    const BoundaryTriangles o = boundaryTriangles(obstacle, 0);
    EXPECT_EQ(o.indices.size(), 6u * 6u);
    EXPECT_FALSE(o.fluidInside);
    SceneDesc flat = open;
    flat.dimension = 2;
    flat.fluid.spacing = 0.01f;
    const BoundaryTriangles f = boundaryTriangles(flat, 0);
    EXPECT_EQ(f.indices.size(), 3u * 6u);  // -x, +x, -z: no y faces in 2-D, no lid
    EXPECT_TRUE(f.twoSided);
    for (const Vec3& p : f.positions) {
        EXPECT_EQ(p.y, 0.f);
        // On the solid side: outside the tank's x-z rectangle or on its border.
        EXPECT_TRUE(p.x <= 0.f || p.x >= 1.f || p.z <= 0.f) << p.x << " " << p.z;
    }
}

// Walls and impostors share the depth buffer: every pixel shows the nearer of the wall plane and
// the sphere cut by it, at that surface's depth.
TEST(Render, WallsAndSpheresHideEachOtherByDepth) {
    context();
    constexpr int W = 256, H = 192;
    Renderer renderer(W, H);
    const Camera cam = orbitCamera(float(W) / H, makeVec3(0.f, 0.f, 0.f), 2.f, 30.f, 20.f);
    // A square wall through the origin, tilted away from facing the eye, two-sided.
    const Vec3 toEye = (cam.eye - cam.target) / length(cam.eye - cam.target);
    Vec3 n = toEye + makeVec3(0.f, 0.f, 0.6f);
    n = n / length(n);
    const Vec3 u = cross(n, makeVec3(0.f, 0.f, 1.f)) / length(cross(n, makeVec3(0.f, 0.f, 1.f)));
    const Vec3 v = cross(n, u);
    const float half = 0.4f;
    BoundaryTriangles wall;
    wall.twoSided = true;
    for (auto [a, b] : {std::pair{-1.f, -1.f}, {1.f, -1.f}, {1.f, 1.f}, {-1.f, 1.f}}) {
        wall.positions.push_back((u * a + v * b) * half);
        wall.normals.push_back(n);
        wall.colors.push_back(Vec4{});
    }
    wall.indices = {0, 1, 2, 0, 2, 3};
    renderer.setWalls({wall});
    const float r = 0.15f;
    const Vec3 c = n * 0.04f + u * 0.05f;  // the plane cuts the sphere off centre
    Particles one;
    one.add(c);
    renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, r);
    FrameStyle style;
    style.colorBar = false;
    style.boundaries = {BoundaryLook{BoundaryDraw::Triangles}};
    renderer.draw(cam, style);
    const std::vector<float> depth = renderer.readDepth();
    int sphereFront = 0, wallFront = 0, wrong = 0, ambiguous = 0;
    float maxErr = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Vec3 d = eyeRay(cam, W, H, x, y);
            float best = 1.f;
            int what = 0;  // 0 none, 1 sphere, 2 wall
            const Vec3 oc = cam.eye - c;
            const float b = dot(d, oc), disc = b * b - (dot(oc, oc) - r * r);
            float zs = 2.f, zw = 2.f;
            if (disc >= 0) zs = project(cam, cam.eye + d * (-b - std::sqrt(disc)), W, H).depth;
            const float denom = dot(d, n);
            if (std::fabs(denom) > 1e-6f) {
                const Vec3 q = cam.eye + d * (-dot(cam.eye, n) / denom);
                if (std::fabs(dot(q, u)) < half && std::fabs(dot(q, v)) < half)
                    zw = project(cam, q, W, H).depth;
            }
            if (std::fabs(zs - zw) < 2e-5f && zs < 2.f) {
                ++ambiguous;  // on the intersection curve
                continue;
            }
            if (zs < zw)
                best = zs, what = 1;
            else if (zw < 2.f)
                best = zw, what = 2;
            const float got = depth[size_t(y) * W + x];
            if (what == 0) {
                wrong += got < 1.f;
                continue;
            }
            if (got >= 1.f) {
                ++wrong;
                continue;
            }
            sphereFront += what == 1;
            wallFront += what == 2;
            const float err = std::fabs(got - best);
            if (err > 1e-4f)
                ++wrong;  // the other surface drawn in front
            else
                maxErr = std::max(maxErr, err);
        }
    std::printf("sphere in front %d px, wall in front %d px, wrong %d, ambiguous %d, max depth error %.2g\n",
                sphereFront, wallFront, wrong, ambiguous, maxErr);
    EXPECT_GT(sphereFront, 300);  // part of the sphere in front of the wall ...
    EXPECT_GT(wallFront, 3000);   // ... the wall hiding the rest of it, and the wall around it
    EXPECT_LE(wrong, 40) << "of " << sphereFront + wallFront << " (rims and edges; " << ambiguous
                         << " ambiguous)";
    EXPECT_LT(maxErr, 1e-5f);
}

// A mesh obstacle placed by a rigid transform covers exactly the pixels of its projected triangles
// (up to its edges), and turning it changes that set.
TEST(Render, PosedMeshCoversItsProjectedTriangles) {
    context();
    constexpr int W = 240, H = 180;
    Renderer renderer(W, H);
    const Camera cam = orbitCamera(float(W) / H, makeVec3(0.f, 0.f, 0.f), 2.f, -50.f, 25.f);
    SceneDesc scene;
    BoundaryDesc ramp;
    ramp.type = BoundaryShape::Mesh;
    ramp.mesh = test::sourcePath("assets/meshes/ramp.obj");
    ramp.orientation = Orientation::Outside;
    ramp.transform.scale = makeVec3(0.8f, 0.6f, 0.5f);
    ramp.transform.translation = makeVec3(-0.4f, -0.3f, -0.25f);
    scene.boundaries.push_back(ramp);
    const BoundaryTriangles t = boundaryTriangles(scene, 0);
    ASSERT_GE(t.indices.size(), 3u * 8u);
    EXPECT_FALSE(t.fluidInside);
    renderer.setWalls({t});
    FrameStyle style;
    style.colorBar = false;
    style.boundaries = {BoundaryLook{BoundaryDraw::Triangles}};

    auto coverage = [&](const RigidMotion& m, std::vector<char>& drawn, std::vector<char>& expected) {
        renderer.setWallPoses({m});
        renderer.draw(cam, style);
        const std::vector<float> depth = renderer.readDepth();
        drawn.assign(size_t(W) * H, 0);
        expected.assign(size_t(W) * H, 0);
        for (size_t i = 0; i < depth.size(); ++i) drawn[i] = depth[i] < 1.f;
        for (size_t k = 0; k < t.indices.size(); k += 3) {
            ScreenPoint p[3];
            for (int j = 0; j < 3; ++j) p[j] = project(cam, m.toWorld(t.positions[t.indices[k + j]]), W, H);
            const float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
            if (area == 0) continue;
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const float px = x + 0.5f, py = y + 0.5f;
                    float e[3];
                    for (int j = 0; j < 3; ++j) {
                        const ScreenPoint &a = p[j], &b = p[(j + 1) % 3];
                        e[j] = ((b.x - a.x) * (py - a.y) - (px - a.x) * (b.y - a.y)) / area;
                    }
                    if (e[0] >= 0 && e[1] >= 0 && e[2] >= 0) expected[size_t(y) * W + x] = 1;
                }
        }
    };
    RigidMotion turned;
    turned.pivotRef = makeVec3(0.f, 0.f, 0.f);
    turned.pivot = makeVec3(0.1f, -0.05f, 0.05f);
    const Vec3 axis = makeVec3(1.f, 2.f, 0.5f);
    turned.q = quatAxisAngle(axis / length(axis), 0.9f);
    turned.moved = 1;
    std::vector<char> drawn0, expected0, drawn1, expected1;
    coverage(RigidMotion{}, drawn0, expected0);
    coverage(turned, drawn1, expected1);
    for (int pose = 0; pose < 2; ++pose) {
        const std::vector<char>& d = pose ? drawn1 : drawn0;
        const std::vector<char>& e = pose ? expected1 : expected0;
        long covered = 0, mismatched = 0;
        for (size_t i = 0; i < d.size(); ++i) covered += e[i], mismatched += d[i] != e[i];
        std::printf("pose %d: %ld px expected, %ld mismatched\n", pose, covered, mismatched);
        EXPECT_GT(covered, 2000) << "pose " << pose;
        EXPECT_LT(mismatched, 0.02 * covered) << "pose " << pose << ": " << mismatched << " of " << covered;
    }
    long changed = 0, covered = 0;
    for (size_t i = 0; i < drawn0.size(); ++i) changed += drawn0[i] != drawn1[i], covered += drawn0[i];
    std::printf("turning it changed %ld of %ld px\n", changed, covered);
    EXPECT_GT(changed, 0.2 * covered) << "the turned mesh covers nearly the same pixels";
}

// A closed tank seen from outside: its near walls (fluid side away from the eye) are not drawn,
// so every fluid pixel is the fluid's own colour, while the far walls frame it; glass walls are
// drawn over it, tinting but not hiding it.
TEST(Render, ClosedTankShowsItsFluidAndGlassShowsItThroughTheWall) {
    context();
    constexpr int W = 320, H = 180;
    Renderer renderer(W, H);
    const Camera cam = orbitCamera(float(W) / H, makeVec3(0.5f, 0.2f, 0.25f), 1.9f, -55.f, 28.f);
    const SceneDesc scene = tankScene({"-x", "+x", "-y", "+y", "-z", "+z"});
    renderer.setWalls({boundaryTriangles(scene, 0)});
    Particles block;
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 8; ++j)
            for (int k = 0; k < 10; ++k)
                block.add(makeVec3(0.05f + 0.04f * i, 0.05f + 0.04f * j, 0.03f + 0.04f * k));
    renderer.setFluid(Backend::Cpu, block.view(), ColorField::Velocity, 1000.f, 0.02f);
    FrameStyle style;
    style.colorBar = false;
    style.uniformFluid = true;
    auto drawAs = [&](BoundaryDraw d) {
        style.boundaries = {BoundaryLook{d}};
        renderer.draw(cam, style);
        return renderer.readColor();
    };
    const Image hidden = drawAs(BoundaryDraw::Hidden), walls = drawAs(BoundaryDraw::Triangles),
                glass = drawAs(BoundaryDraw::Glass);
    long fluid = 0, changedByWalls = 0, wallPixels = 0, tinted = 0, stillBlue = 0;
    int maxTint = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const uint8_t *h = hidden.pixel(x, y), *w = walls.pixel(x, y), *g = glass.pixel(x, y);
            if (onBackground(h, hidden)) {
                wallPixels += !onBackground(w, hidden);
                continue;
            }
            ++fluid;
            changedByWalls += h[0] != w[0] || h[1] != w[1] || h[2] != w[2];
            const int tint = std::max({std::abs(g[0] - h[0]), std::abs(g[1] - h[1]), std::abs(g[2] - h[2])});
            tinted += tint > 2;
            maxTint = std::max(maxTint, tint);
            stillBlue += g[2] > g[0] + 20;
        }
    std::printf(
        "fluid %ld px, changed by walls %ld, wall px %ld, tinted by glass %ld (max %d), still blue %ld\n",
        fluid, changedByWalls, wallPixels, tinted, maxTint, stillBlue);
    EXPECT_GT(fluid, 3000);
    EXPECT_EQ(changedByWalls, 0) << "a wall in front of the fluid";
    EXPECT_GT(wallPixels, 5000) << "the far walls and the floor frame the fluid";
    EXPECT_GT(tinted, 0.9 * fluid) << "the glass near walls lie over the fluid";
    EXPECT_GT(stillBlue, 0.9 * fluid) << "the fluid shows through the glass";
    EXPECT_LT(maxTint, 160);
    // Frames are opaque: the blended glass leaves alpha below 1 in the framebuffer, and the read-back
    // sets it (a clear of the alpha channel alone).
    long translucent = 0;
    for (size_t i = 3; i < glass.rgba.size(); i += 4) translucent += glass.rgba[i] != 255;
    EXPECT_EQ(translucent, 0);
}

namespace {

// assets/meshes/sphere.obj written again with a material (diffuse red) and, when `normals`, the
// sphere's own normals as vertex normals.
std::string sphereWithMaterial(const std::string& dir, bool normals) {
    const std::string src = test::readText(test::sourcePath("assets/meshes/sphere.obj"));
    std::string out = "mtllib red.mtl\nusemtl red\n";
    std::istringstream in(src);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream l(line);
        std::string tag;
        l >> tag;
        if (tag == "v") {
            float x, y, z;
            l >> x >> y >> z;
            out += line + "\n";
            const float n = std::sqrt(x * x + y * y + z * z);
            if (normals)
                out += "vn " + std::to_string(x / n) + " " + std::to_string(y / n) + " " +
                       std::to_string(z / n) + "\n";
        } else if (tag == "f") {
            int a, b, c;
            l >> a >> b >> c;
            if (normals)
                out += "f " + std::to_string(a) + "//" + std::to_string(a) + " " + std::to_string(b) + "//" +
                       std::to_string(b) + " " + std::to_string(c) + "//" + std::to_string(c) + "\n";
            else
                out += line + "\n";
        }
    }
    const std::string path = dir + (normals ? "/smooth.obj" : "/flat.obj");
    std::ofstream(path) << out;
    std::ofstream(dir + "/red.mtl") << "newmtl red\nKd 0.8 0.1 0.1\n";
    return path;
}

}  // namespace

// A mesh's file normals make it smooth (the vertices shared, the normals the file's), a file
// without them is drawn flat (each triangle its own normal), and its material's diffuse colour
// is the wall's: the smooth sphere's shading has no steps between neighbouring pixels where the
// flat one steps at every edge, both red.
TEST(Render, MeshNormalsAndMaterialColourFromTheFile) {
    context();
    const std::string dir = test::tempDir("mesh_material");
    SceneDesc scene;
    BoundaryDesc sphere;
    sphere.type = BoundaryShape::Mesh;
    sphere.orientation = Orientation::Outside;
    scene.boundaries = {sphere, sphere};
    scene.boundaries[0].mesh = sphereWithMaterial(dir, true);
    scene.boundaries[1].mesh = sphereWithMaterial(dir, false);
    const BoundaryTriangles smooth = boundaryTriangles(scene, 0), flat = boundaryTriangles(scene, 1);
    ASSERT_EQ(smooth.indices.size(), flat.indices.size());
    const size_t tris = smooth.indices.size() / 3;
    EXPECT_LT(smooth.positions.size(), tris) << "a smooth mesh shares its vertices";
    EXPECT_EQ(flat.positions.size(), 3 * tris) << "a flat sphere splits them at every edge";
    for (size_t i = 0; i < smooth.positions.size(); ++i) {
        const Vec3 p = smooth.positions[i];
        EXPECT_NEAR(dot(smooth.normals[i], p / length(p)), 1.f, 1e-4f);
        EXPECT_FLOAT_EQ(smooth.colors[i].x, 0.8f);
        EXPECT_FLOAT_EQ(smooth.colors[i].w, 1.f);
    }
    for (size_t k = 0; k < flat.indices.size(); k += 3) {
        const Vec3 a = flat.positions[flat.indices[k]], b = flat.positions[flat.indices[k + 1]],
                   c = flat.positions[flat.indices[k + 2]];
        const Vec3 n = cross(b - a, c - a);
        for (int j = 0; j < 3; ++j)
            EXPECT_NEAR(dot(flat.normals[flat.indices[k + j]], n / length(n)), 1.f, 1e-5f);
    }
    constexpr int W = 200, H = 200;
    Renderer renderer(W, H);
    CameraDesc desc;
    desc.target = makeVec3(0.f, 0.f, 0.f);
    desc.distance = 1.6f;
    const Camera cam = Camera::orbit(desc, 1.f);
    renderer.setWalls({smooth, flat});
    FrameStyle style;
    style.colorBar = false;
    long steps[2] = {0, 0}, red[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        style.boundaries = {BoundaryLook{k == 0 ? BoundaryDraw::Triangles : BoundaryDraw::Hidden},
                            BoundaryLook{k == 1 ? BoundaryDraw::Triangles : BoundaryDraw::Hidden}};
        renderer.draw(cam, style);
        const Image img = renderer.readColor();
        const std::vector<float> depth = renderer.readDepth();
        // Steps within 0.7 of the silhouette's radius (at the limb the smooth shading is steep too).
        const float focal = 0.5f * H / std::tan(0.5f * cam.fovY);
        const float rim = 0.7f * focal * 0.5f / std::sqrt(desc.distance * desc.distance - 0.25f);
        for (int y = 1; y < H - 1; ++y)
            for (int x = 1; x < W - 1; ++x) {
                if (depth[size_t(y) * W + x] >= 1.f) continue;
                const uint8_t *p = img.pixel(x, y), *q = img.pixel(x + 1, y);
                red[k] += p[0] > 2 * p[1] + 20 && p[0] > 2 * p[2] + 20;
                const float dx = x + 0.5f - 0.5f * W, dy = y + 0.5f - 0.5f * H;
                if (dx * dx + dy * dy < rim * rim) steps[k] += std::abs(int(p[0]) - int(q[0])) >= 6;
            }
    }
    std::printf("red px smooth %ld flat %ld; shading steps smooth %ld flat %ld\n", red[0], red[1], steps[0],
                steps[1]);
    EXPECT_GT(red[0], 15000);
    EXPECT_GT(red[1], 15000);
    EXPECT_GT(steps[1], 300) << "the flat sphere steps at its edges";
    EXPECT_LT(steps[0] * 5, steps[1]) << "smooth: " << steps[0] << " steps, flat: " << steps[1];
}

namespace {

// The orientation (degrees from the vertical, positive turning the top towards +x on screen)
// and centroid of the pixels of one colour: the principal axis of their second moments.
struct Blob {
    long pixels = 0;
    double cx = 0, cy = 0, angle = 0;
};
Blob redBlob(const Image& img) {
    Blob b;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.pixel(x, y);
            if (!(p[0] > 90 && p[1] < 70 && p[2] < 70)) continue;
            ++b.pixels;
            sx += x, sy += y, sxx += double(x) * x, syy += double(y) * y, sxy += double(x) * y;
        }
    if (!b.pixels) return b;
    b.cx = sx / b.pixels, b.cy = sy / b.pixels;
    const double mxx = sxx / b.pixels - b.cx * b.cx, myy = syy / b.pixels - b.cy * b.cy,
                 mxy = sxy / b.pixels - b.cx * b.cy;
    const double theta = 0.5 * std::atan2(2 * mxy, mxx - myy);  // the major axis from +x (y down)
    double dx = std::cos(theta), dy = std::sin(theta);
    if (dy > 0) dx = -dx, dy = -dy;  // pointing up the screen
    b.angle = std::atan2(dx, -dy) * 180.0 / M_PI;
    return b;
}

}  // namespace

// The rotating paddle (5 rad/s about y) drawn as its triangles in its own colour: frame k at
// t = 0.1 k shows it turned by 5 t rad about its centre, and render --from a run's snapshots draws
// the same frames.
TEST(RenderCli, TurningPaddleIsDrawnAtItsPoseInEveryFrame) {
    const std::string scene =
        test::presetPath("rotating_paddle") + " --set fluid.spacing=0.02 --set 'boundaries.1.color=[1,0,0]'";
    const std::string common = " --fps 10 --size 640x360 --backend cpu --quiet --no-colorbar";
    const std::string direct = test::tempDir("paddle_direct"), run = test::tempDir("paddle_run"),
                      from = test::tempDir("paddle_from");
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + scene + common + " --time 0.2 --out " + direct, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("run " + scene +
                                  " --set output.snapshot_every=0.1 --time 0.2 --backend cpu --quiet"
                                  " --out " +
                                  run,
                              &log),
              0)
        << log;
    ASSERT_EQ(
        test::runOrilla("render " + run + "/params.json --from " + run + common + " --out " + from, &log), 0)
        << log;
    Blob first;
    for (long k = 0; k < 3; ++k) {
        SCOPED_TRACE(k);
        char name[32];
        std::snprintf(name, sizeof(name), "/frames/frame_%06ld.png", k);
        const Image img = readPng(direct + name);
        const Blob b = redBlob(img);
        ASSERT_GT(b.pixels, 500);
        EXPECT_NEAR(b.angle, 5.0 * 0.1 * k * 180.0 / M_PI, 3.0);
        if (k == 0) first = b;
        // It turns about its centre, the pivot.
        EXPECT_NEAR(b.cx, first.cx, 2.0);
        EXPECT_NEAR(b.cy, first.cy, 2.0);
        EXPECT_NEAR(b.pixels, first.pixels, 0.08 * first.pixels);
        std::printf("frame %ld: %ld px at %.2f deg, centre (%.1f, %.1f)\n", k, b.pixels, b.angle, b.cx, b.cy);
        const Blob f = redBlob(readPng(from + name));
        EXPECT_NEAR(f.angle, b.angle, 1.0) << "render --from";
        EXPECT_NEAR(f.cx, b.cx, 1.0) << "render --from";
    }
}

// The stored snapshots of tests/golden/<case> rendered with their scene's look, against their
// golden frames: a mesh obstacle scene in an open-top tank, a glass tank, the paddle turned.
TEST(RenderCli, BoundaryGoldenFrames) {
    for (const char* name : {"mesh_obstacles_small", "tank_glass", "paddle_turned"}) {
        SCOPED_TRACE(name);
        const std::string golden = test::sourcePath(std::string("tests/golden/") + name);
        const std::string out = test::tempDir(std::string("golden_") + name);
        std::string log;
        ASSERT_EQ(test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                                      " --frames 1 --size 320x180 --backend cpu --quiet --overwrite --out " +
                                      out + " --compare " + golden,
                                  &log),
                  0)
            << log;
        EXPECT_NE(log.find("compare frame_000000.png: ok"), std::string::npos) << log;
    }
}

// The scene's look from the command line: the background colour, the key light (lit from above,
// the floor and the tops of the fluid are brighter than lit from below), and the surface mode
// refracting the tank's walls (the water over the walls differs from the water over nothing).
TEST(RenderCli, SceneLookSetsBackgroundLightAndTheSurfacesScene) {
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string base = "render " + golden + "/scene.json --resume " + golden +
                             " --frames 1 --size 320x180 --backend cpu --quiet --no-colorbar --out ";
    auto frame = [&](const std::string& name, const std::string& args) {
        const std::string out = test::tempDir("look_" + name);
        std::string log;
        EXPECT_EQ(test::runOrilla(base + out + " " + args, &log), 0) << log;
        return readPng(out + "/frames/frame_000000.png");
    };
    const Image white = frame("white", "--set 'render.background=[1,1,1]'");
    for (int c = 0; c < 3; ++c) EXPECT_EQ(white.pixel(0, white.height - 1)[c], 255);
    const Image above = frame("above", "--set 'render.light_direction=[0,0,1]'"),
                below = frame("below", "--set 'render.light_direction=[0,0,-1]'");
    // Over the pixels of the scene (the background is the same in both).
    double sumAbove = 0, sumBelow = 0;
    const uint8_t* background = above.pixel(0, above.height - 1);
    for (size_t i = 0; i < above.rgba.size(); i += 4) {
        if (std::memcmp(&above.rgba[i], background, 3) == 0 &&
            std::memcmp(&below.rgba[i], background, 3) == 0)
            continue;
        for (int c = 0; c < 3; ++c) sumAbove += above.rgba[i + c], sumBelow += below.rgba[i + c];
    }
    std::printf("scene lit from above %.0f, from below %.0f (channel sums)\n", sumAbove, sumBelow);
    EXPECT_GT(sumAbove, 1.2 * sumBelow);  // measured 1.39
    const Image walls = frame("surface_walls", "--surface"),
                bare = frame("surface_bare", "--surface --set render.boundaries=hidden");
    long water = 0, refracted = 0;
    for (int y = 0; y < walls.height; ++y)
        for (int x = 0; x < walls.width; ++x) {
            const uint8_t *p = walls.pixel(x, y), *q = bare.pixel(x, y);
            if (!(p[2] > p[0] + 40 && p[2] > 90)) continue;
            ++water;
            refracted += std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 6;
        }
    std::printf("water %ld px, %ld showing the walls behind\n", water, refracted);
    EXPECT_GT(water, 1500);
    EXPECT_GT(refracted, 0.3 * water);
}

namespace {

// Ray-box slab test: the entry distance of o + t d into [lo, hi], or -1.
float rayBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi) {
    float t0 = 0.f, t1 = 1e30f;
    for (int a = 0; a < 3; ++a) {
        const float oa = component(o, a), da = component(d, a);
        if (std::fabs(da) < 1e-12f) {
            if (oa < component(lo, a) || oa > component(hi, a)) return -1.f;
            continue;
        }
        float ta = (component(lo, a) - oa) / da, tb = (component(hi, a) - oa) / da;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    return t0 <= t1 ? t0 : -1.f;
}
bool raySphere(Vec3 o, Vec3 d, Vec3 c, float r) {
    const Vec3 oc = o - c;
    const float b = dot(d, oc), disc = b * b - (dot(oc, oc) - r * r);
    return disc >= 0 && -b + std::sqrt(disc) > 0;
}

// The shadow tests' frame: the 2 m tank's walls (the faces given, the other boundaries after it)
// drawn as triangles under a world key light, seen from above at an angle.
struct LitTank {
    static constexpr int W = 320, H = 240;
    bool contextMade = (context(), true);  // first: the renderer needs the GL context
    Renderer renderer{W, H};
    Camera cam = orbitCamera(float(W) / H, makeVec3(0.f, 0.f, 0.f), 2.5f, -70.f, 60.f);
    Vec3 light = makeVec3(0.5f, 0.3f, 1.f) / length(makeVec3(0.5f, 0.3f, 1.f));
    FrameStyle style;
    LitTank(std::vector<std::string> faces, std::vector<BoundaryDesc> others = {}) {
        SceneDesc scene;
        BoundaryDesc tank;
        tank.box = Box{makeVec3(-1.f, -1.f, 0.f), makeVec3(1.f, 1.f, 1.f)};
        tank.faces = std::move(faces);
        scene.boundaries = {tank};
        scene.boundaries.insert(scene.boundaries.end(), others.begin(), others.end());
        std::vector<BoundaryTriangles> walls;
        for (size_t b = 0; b < scene.boundaries.size(); ++b) walls.push_back(boundaryTriangles(scene, int(b)));
        renderer.setWalls(walls);
        style.colorBar = false;
        style.lightDirection = light;
        style.boundaries.assign(scene.boundaries.size(), BoundaryLook{BoundaryDraw::Triangles});
    }
};

}  // namespace

// A world key light casts shadows: a floor under a fluid sphere and a post (an obstacle box) is
// dark exactly where the ray from the floor towards the light meets the sphere or the post, and lit
// elsewhere; the tank's lid, which the camera does not draw (its fluid side faces away), casts
// none. Without shadows the floor is lit everywhere.
TEST(Render, KeyLightShadowsFallWhereTheLightIsBlocked) {
    BoundaryDesc post;
    post.box = Box{makeVec3(0.3f, 0.2f, 0.f), makeVec3(0.4f, 0.3f, 0.4f)};
    post.orientation = Orientation::Outside;
    LitTank frame({"-z", "+z"}, {post});
    auto& [contextMade, renderer, cam, light, style] = frame;
    constexpr int W = LitTank::W, H = LitTank::H;
    const Vec3 centre = makeVec3(-0.3f, -0.2f, 0.3f);
    const float r = 0.1f;
    Particles one;
    one.add(centre);
    renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, r);
    renderer.draw(cam, style);
    const Image shadowed = renderer.readColor();
    style.shadows = false;
    renderer.draw(cam, style);
    const Image plain = renderer.readColor();
    // The floor's lit and unlit greys: 0.62 (0.35 + 0.65 n.l) and 0.62 0.35.
    const float lit = 0.62f * (0.35f + 0.65f * light.z) * 255.f, dark = 0.62f * 0.35f * 255.f;
    long floor = 0, expectedDark = 0, wrong = 0, darkWithout = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Vec3 d = eyeRay(cam, W, H, x, y);
            if (d.z >= 0) continue;
            const float t = -cam.eye.z / d.z;
            const Vec3 q = cam.eye + d * t;
            if (std::fabs(q.x) > 0.98f || std::fabs(q.y) > 0.98f) continue;
            // The camera sees the floor here (not the sphere or the post).
            if (raySphere(cam.eye, d, centre, r * 1.05f)) continue;
            const float tPost = rayBox(cam.eye, d, post.box.min - makeVec3(0.01f, 0.01f, 0.f),
                                       post.box.max + makeVec3(0.01f, 0.01f, 0.01f));
            if (tPost >= 0 && tPost < t) continue;
            // Near a shadow's edge the filter blurs: skip the points whose verdict changes within
            // 1 cm.
            auto blocked = [&](Vec3 p) {
                return raySphere(p, light, centre, r) || rayBox(p, light, post.box.min, post.box.max) >= 0;
            };
            const bool inShadow = blocked(q);
            bool edge = false;
            for (auto [ex, ey] : {std::pair{0.01f, 0.f}, {-0.01f, 0.f}, {0.f, 0.01f}, {0.f, -0.01f}})
                edge = edge || blocked(q + makeVec3(ex, ey, 0.f)) != inShadow;
            if (edge) continue;
            ++floor;
            expectedDark += inShadow;
            const float g = shadowed.pixel(x, y)[1], g0 = plain.pixel(x, y)[1];
            const bool drawnDark = std::fabs(g - dark) < std::fabs(g - lit);
            wrong += drawnDark != inShadow;
            darkWithout += std::fabs(g0 - dark) < std::fabs(g0 - lit);
        }
    std::printf("floor %ld px, %ld in shadow, %ld wrong, %ld dark without shadows\n", floor, expectedDark,
                wrong, darkWithout);
    EXPECT_GT(floor, 20000);
    EXPECT_GT(expectedDark, 500);
    EXPECT_LT(wrong, 0.2 * expectedDark);  // measured 0.10 (the filter's blur beyond 1 cm, the post's foot)
    EXPECT_EQ(darkWithout, 0);
}

// The shadow map's fluid casters as compute splats (render.compute_splats, where a caster spans
// at most kMaxSplatSide texels) cast the shadows of the quads: a slab of small spheres over the
// floor, drawn with and without the splats, gives the same frame, and the shadow is there.
TEST(Render, ShadowSplatsCastTheQuadsShadows) {
    LitTank scene({"-z"});
    auto& [contextMade, renderer, cam, light, style] = scene;
    const float r = 0.01f;
    Particles slab;
    for (int i = 0; i < 24; ++i)
        for (int j = 0; j < 24; ++j)
            for (int k = 0; k < 3; ++k)
                slab.add(makeVec3(-0.3f + 0.015f * i, -0.3f + 0.015f * j, 0.4f + 0.015f * k));
    renderer.setFluid(Backend::Cpu, slab.view(), ColorField::Velocity, 1000.f, r);
    renderer.setParticleBounds(makeVec3(-0.3f, -0.3f, 0.4f), makeVec3(0.05f, 0.05f, 0.45f));
    std::array<Image, 2> frame;
    for (int splats = 0; splats < 2; ++splats) {
        style.computeSplats = splats == 1;
        renderer.draw(cam, style);
        frame[splats] = renderer.readColor();
    }
    style.shadows = false;
    renderer.draw(cam, style);
    const Image unshadowed = renderer.readColor();
    long differs = 0, shadowed = 0;
    int maxChannel = 0;
    for (size_t p = 0; p < frame[0].rgba.size(); p += 4) {
        int m = 0, s = 0;
        for (int c = 0; c < 3; ++c) {
            m = std::max(m, std::abs(int(frame[0].rgba[p + c]) - int(frame[1].rgba[p + c])));
            s = std::max(s, std::abs(int(frame[0].rgba[p + c]) - int(unshadowed.rgba[p + c])));
        }
        differs += m > 0;
        maxChannel = std::max(maxChannel, m);
        shadowed += s > 8;
    }
    std::printf("%ld pixels shadowed; splats against quads: %ld pixels differ, by at most %d\n", shadowed,
                differs, maxChannel);
    EXPECT_GT(shadowed, 2000);
    EXPECT_LE(differs, 20);  // a texel on a caster's rim, rounded otherwise in another stage
    EXPECT_LE(maxChannel, 40);
}

// Samples are drawn per boundary: only those of the boundaries whose style is samples (a bare
// style, as orilla compare's method pictures use, draws every boundary's).
TEST(Render, SamplesAreDrawnOnlyForTheBoundariesDrawnAsSamples) {
    context();
    constexpr int W = 160, H = 120;
    Renderer renderer(W, H);
    CameraDesc desc;
    desc.target = makeVec3(0.f, 0.f, 0.f);
    desc.distance = 2.f;
    const Camera cam = Camera::orbit(desc, float(W) / H);
    const Vec3 toEye = (cam.eye - cam.target) / length(cam.eye - cam.target);
    const Vec3 side = cross(toEye, makeVec3(0.f, 0.f, 1.f)) / length(cross(toEye, makeVec3(0.f, 0.f, 1.f)));
    const Vec3 a = side * 0.4f, b = side * -0.4f;  // boundary 0's sample and boundary 1's
    renderer.setBoundary({toVec4(a), toVec4(b)}, {toEye, toEye}, {0, 1}, 0.08f);
    auto covered = [&](const FrameStyle& style) {
        renderer.draw(cam, style);
        const std::vector<float> depth = renderer.readDepth();
        std::pair<bool, bool> c;
        for (int k = 0; k < 2; ++k) {
            const ScreenPoint p = project(cam, k ? b : a, W, H);
            (k ? c.second : c.first) = depth[size_t(p.y) * W + size_t(p.x)] < 1.f;
        }
        return c;
    };
    FrameStyle style;
    style.colorBar = false;
    EXPECT_EQ(covered(style), std::make_pair(true, true));
    style.boundaries = {BoundaryLook{BoundaryDraw::Samples}, BoundaryLook{BoundaryDraw::Triangles}};
    EXPECT_EQ(covered(style), std::make_pair(true, false));
    style.boundaries = {BoundaryLook{BoundaryDraw::Hidden}, BoundaryLook{BoundaryDraw::Samples}};
    EXPECT_EQ(covered(style), std::make_pair(false, true));
}
