// The renderer against what a golden image cannot check: one impostor's pixel radius and depth
// values against the projection maths, the colour bar's colours and labels; image comparison;
// `orilla render` end to end (a golden frame from a stored snapshot, rendered by whatever GL the
// machine has: llvmpipe in CI), its bad-input handling and its video.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "render/camera.h"
#include "render/colormap.h"
#include "render/egl_context.h"
#include "render/frame_encoder.h"
#include "render/image.h"
#include "render/overlay.h"
#include "render/renderer.h"
#include "render/video_writer.h"
#include "sim/core/backend.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/params.h"
#include "tests/support/render_support.h"
#include "tests/support/test_support.h"
#include "tests/support/video_probe.h"

namespace fs = std::filesystem;
using namespace orilla;
using namespace orilla::render;

namespace {

using test::context;

// One particle on the host, drawn alone (no boundary, no colour bar).
using OneParticle = test::HostParticles;

// Ray-sphere intersection of the eye ray through pixel centre (px, py): the expected depth value.
bool expectedDepth(const Camera& c, Vec3 centre, float r, int w, int h, int px, int py, float* depth) {
    const Vec3 f = (c.target - c.eye) / length(c.target - c.eye);
    const Vec3 s = cross(f, c.up) / length(cross(f, c.up));
    const Vec3 u = cross(s, f);
    const float t = std::tan(0.5f * c.fovY);
    const float ndcX = (px + 0.5f) / w * 2.f - 1.f, ndcY = 1.f - (py + 0.5f) / h * 2.f;
    Vec3 d = f + s * (ndcX * t * c.aspect) + u * (ndcY * t);
    d = d / length(d);
    const Vec3 oc = c.eye - centre;
    const float b = dot(d, oc), disc = b * b - (dot(oc, oc) - r * r);
    if (disc < 0) return false;
    *depth = project(c, c.eye + d * (-b - std::sqrt(disc)), w, h).depth;
    return true;
}

// The impostor tests' frame: 256x192, the camera 2 m from the origin and off every axis, no bar.
CameraDesc impostorCamera() {
    CameraDesc desc;
    desc.target = makeVec3(0.f, 0.f, 0.f);
    desc.distance = 2.f;
    desc.azimuth = 30.f;
    desc.elevation = 20.f;
    desc.fov = 40.f;
    return desc;
}
struct ImpostorScene {
    static constexpr int W = 256, H = 192;
    bool contextMade = (context(), true);  // first: the renderer needs the GL context
    Renderer renderer{W, H};
    CameraDesc desc = impostorCamera();
    Camera cam = Camera::orbit(desc, float(W) / H);
    FrameStyle style = [] {
        FrameStyle s;
        s.colorBar = false;
        return s;
    }();
};

}  // namespace

TEST(Render, ContextIsGl43Core) {
    EXPECT_NE(context().description().find("OpenGL"), std::string::npos) << context().description();
}

TEST(Render, ImpostorRadiusAndDepthMatchTheProjection) {
    ImpostorScene scene;
    auto& [contextMade, renderer, desc, cam, style] = scene;
    constexpr int W = ImpostorScene::W, H = ImpostorScene::H;
    const float r = 0.15f;

    // On the axis: the silhouette is a circle of radius f r / sqrt(D^2 - r^2) pixels, with
    // f = (H / 2) / tan(fov / 2) (a tangent cone of half-angle asin(r / D)).
    {
        OneParticle one;
        one.add(Vec3{});
        renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, r);
        renderer.draw(cam, style);
        const std::vector<float> depth = renderer.readDepth();
        const float focal = 0.5f * H / std::tan(0.5f * cam.fovY);
        const float radiusPx = focal * r / std::sqrt(desc.distance * desc.distance - r * r);
        int row = 0, col = 0;
        for (int x = 0; x < W; ++x) row += depth[(H / 2) * W + x] < 1.f;
        for (int y = 0; y < H; ++y) col += depth[y * W + W / 2] < 1.f;
        EXPECT_NEAR(row, 2 * radiusPx, 1.5) << "expected radius " << radiusPx << " px";
        EXPECT_NEAR(col, 2 * radiusPx, 1.5);
        // The nearest point of the sphere, D - r from the eye, at the centre pixel.
        const float dNear = project(cam, cam.eye + (cam.target - cam.eye) * ((desc.distance - r) / desc.distance), W, H).depth;
        EXPECT_NEAR(depth[(H / 2) * W + W / 2], dNear, 1e-5f);  // ~1 mm at this depth
    }
    // Off the axis: every pixel's coverage and depth against the ray-sphere intersection.
    {
        const Vec3 c = makeVec3(0.3f, -0.25f, 0.2f);
        OneParticle one;
        one.add(c);
        renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, r);
        renderer.draw(cam, style);
        const std::vector<float> depth = renderer.readDepth();
        int covered = 0, expected = 0, mismatched = 0;
        float maxErr = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                float e = 0;
                const bool hit = expectedDepth(cam, c, r, W, H, x, y, &e);
                const bool drawn = depth[y * W + x] < 1.f;
                covered += drawn;
                expected += hit;
                mismatched += hit != drawn;
                if (hit && drawn) maxErr = std::max(maxErr, std::fabs(depth[y * W + x] - e));
            }
        EXPECT_GT(expected, 500);
        EXPECT_LE(mismatched, 6) << covered << " drawn, " << expected << " expected";  // rim pixels
        EXPECT_LT(maxErr, 1e-5f);  // d(depth)/dz ~ n / z^2 = 0.01 per metre here: ~1 mm
    }
}

// Point sprites (render.point_sprites): the same pixels as the quads, each against the ray-sphere
// intersection — on the axis, off it and at the frame's corner, where the projection stretches
// the silhouette most; and quads where a particle may come near the eye.
TEST(Render, PointSpritesCoverTheSilhouetteAndItsDepth) {
    ImpostorScene scene;
    auto& [contextMade, renderer, desc, cam, style] = scene;
    style.computeSplats = false;  // the GL's sprites (ComputeSplatsGiveTheSpritesPixels: the splats)
    constexpr int W = ImpostorScene::W, H = ImpostorScene::H;
    const float r = 0.08f;
    const Vec3 f = (cam.target - cam.eye) / length(cam.target - cam.eye);
    const Vec3 side = cross(f, cam.up) / length(cross(f, cam.up)), up = cross(side, f);
    const float t = std::tan(0.5f * cam.fovY);
    // The depth buffer drawn with quads, then with sprites.
    auto quadsThenSprites = [&] {
        std::array<std::vector<float>, 2> depth;
        for (int points = 0; points < 2; ++points) {
            style.pointSprites = points == 1;
            renderer.draw(cam, style);
            depth[points] = renderer.readDepth();
        }
        return depth;
    };
    // Through the frame's corner at 75 % of its half-diagonal, 2 m from the eye.
    const Vec3 corner = cam.eye + (f + side * (0.75f * t * cam.aspect) + up * (0.75f * t)) * 2.f;
    for (const Vec3 c : {cam.target, makeVec3(0.3f, -0.25f, 0.2f), corner}) {
        OneParticle one;
        one.add(c);
        renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, r);
        renderer.setParticleBounds(c - makeVec3(0.5f, 0.5f, 0.5f) * r, c + makeVec3(0.5f, 0.5f, 0.5f) * r);
        ASSERT_EQ(renderer.impostors(cam, style), Impostors::Sprites);
        const std::array<std::vector<float>, 2> depth = quadsThenSprites();
        int expected = 0, mismatched[2] = {0, 0};
        float maxErr[2] = {0, 0};
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                float e = 0;
                const bool hit = expectedDepth(cam, c, r, W, H, x, y, &e);
                expected += hit;
                for (int k = 0; k < 2; ++k) {
                    const float d = depth[k][size_t(y) * W + x];
                    mismatched[k] += hit != (d < 1.f);
                    if (hit && d < 1.f) maxErr[k] = std::max(maxErr[k], std::fabs(d - e));
                }
            }
        std::printf("sphere at (%.2f, %.2f, %.2f): %d pixels; mismatched: quads %d, sprites %d; depth error "
                    "%.1e / %.1e\n", c.x, c.y, c.z, expected, mismatched[0], mismatched[1], maxErr[0], maxErr[1]);
        EXPECT_GT(expected, 150);
        EXPECT_LE(mismatched[1], 4);  // rim pixels
        EXPECT_LT(maxErr[1], 1e-5f);
    }
    // Overlapping spheres (a lattice at 1.5 radii, as the fluid's spheres overlap): per pixel the
    // nearest of them, in both modes.
    {
        OneParticle many;
        std::vector<Vec3> centres;
        for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j)
                for (int k = 0; k < 6; ++k) centres.push_back(makeVec3(i - 2.5f, j - 2.5f, k - 2.5f) * (1.5f * 0.03f));
        for (const Vec3& c : centres) many.add(c);
        renderer.setFluid(Backend::Cpu, many.view(), ColorField::Velocity, 1000.f, 0.03f);
        renderer.setParticleBounds(makeVec3(-0.2f, -0.2f, -0.2f), makeVec3(0.2f, 0.2f, 0.2f));
        ASSERT_EQ(renderer.impostors(cam, style), Impostors::Sprites);
        const std::array<std::vector<float>, 2> depth = quadsThenSprites();
        int expected = 0, mismatched[2] = {0, 0};
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                float nearest = 2.f;
                for (const Vec3& c : centres) {
                    float e = 0;
                    if (expectedDepth(cam, c, 0.03f, W, H, x, y, &e)) nearest = std::min(nearest, e);
                }
                expected += nearest < 2.f;
                // A pixel on a nearer sphere's rim may show the one behind it instead (1e-5 of
                // depth is about a millimetre here, the spheres lie 4.5 cm apart): a rim pixel.
                for (int k = 0; k < 2; ++k) {
                    const float d = depth[k][size_t(y) * W + x];
                    mismatched[k] += (nearest < 2.f) != (d < 1.f) || (nearest < 2.f && std::fabs(d - nearest) > 1e-5f);
                }
            }
        std::printf("216 overlapping spheres: %d pixels; rim pixels not the nearest sphere's: quads %d, sprites %d\n",
                    expected, mismatched[0], mismatched[1]);
        EXPECT_GT(expected, 1500);
        EXPECT_LE(mismatched[1], 8);
    }
    // Bounds beyond the frame's edge (a sphere there may be cut by it), quads.
    renderer.setParticleBounds(corner, corner + side * 2.f);
    EXPECT_EQ(renderer.impostors(cam, style), Impostors::Quads);
    // Near the eye (the bounds 10 radii from it), quads.
    renderer.setParticleBounds(cam.eye + f * 0.3f, cam.eye + f * 0.33f);  // 10 radii of 0.03
    EXPECT_EQ(renderer.impostors(cam, style), Impostors::Quads);
    style.pointSprites = false;
    renderer.setParticleBounds(cam.target, cam.target);
    EXPECT_EQ(renderer.impostors(cam, style), Impostors::Quads) << "render.point_sprites = false";
}

// Compute splats (render.compute_splats): the same pixels as the point sprites, in every output
// the fluid has — its shaded spheres and their depth, and the surface mode's depth, thickness and
// spray — for overlapping spheres coloured by a field, some of them spray, one at the frame's
// corner; and the sprites where a sprite could be larger than the splats take.
TEST(Render, ComputeSplatsGiveTheSpritesPixels) {
    ImpostorScene scene;
    auto& [contextMade, renderer, desc, cam, style] = scene;
    const float r = 0.03f;
    const Vec3 f = (cam.target - cam.eye) / length(cam.target - cam.eye);
    const Vec3 side = cross(f, cam.up) / length(cross(f, cam.up)), up = cross(side, f);
    const float t = std::tan(0.5f * cam.fovY);
    OneParticle many;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            for (int k = 0; k < 6; ++k) {
                many.add(makeVec3(i - 2.5f, j - 2.5f, k - 2.5f) * (1.5f * r));
                many.v.back() = toVec4(makeVec3(0.1f * float((i * 7 + j * 3 + k) % 11), 0.f, 0.f));
                if ((i + 2 * j + 3 * k) % 9 == 0) many.rho.back() = 200.f;  // spray below 0.35 rho0
            }
    many.add(cam.eye + (f + side * (0.6f * t * cam.aspect) + up * (0.6f * t)) * 2.f);
    renderer.setFluid(Backend::Cpu, many.view(), ColorField::Velocity, 1000.f, r);
    Vec3 lo = xyz(many.x[0]), hi = lo;
    for (const Vec4& x : many.x) lo = vmin(lo, xyz(x)), hi = vmax(hi, xyz(x));
    renderer.setParticleBounds(lo, hi);
    style.rangeMax = 1.f;
    style.sprayBelow = 0.35f;
    ASSERT_EQ(renderer.impostors(cam, style), Impostors::Splats);
    for (const bool surface : {false, true}) {
        style.surface = surface;
        std::array<Image, 2> color;
        std::array<std::vector<float>, 2> depth;
        for (int splats = 0; splats < 2; ++splats) {
            style.computeSplats = splats == 1;
            ASSERT_EQ(renderer.impostors(cam, style), splats ? Impostors::Splats : Impostors::Sprites);
            renderer.draw(cam, style);
            color[splats] = renderer.readColor();
            depth[splats] = renderer.readDepth();
        }
        int covered = 0, coverageDiffers = 0, maxChannel = 0;
        float maxDepth = 0;
        for (size_t i = 0; i < depth[0].size(); ++i) {
            const bool a = depth[0][i] < 1.f, b = depth[1][i] < 1.f;
            covered += a;
            coverageDiffers += a != b;
            if (a && b) maxDepth = std::max(maxDepth, std::fabs(depth[0][i] - depth[1][i]));
        }
        for (size_t i = 0; i < color[0].rgba.size(); ++i)
            maxChannel = std::max(maxChannel, std::abs(int(color[0].rgba[i]) - int(color[1].rgba[i])));
        std::printf(
            "%s: %d pixels drawn; splats against sprites: coverage differs at %d, depth by %.1e, "
            "colour channels by %d\n",
            surface ? "surface" : "spheres", covered, coverageDiffers, maxDepth, maxChannel);
        EXPECT_GT(covered, 1500);
        EXPECT_LE(coverageDiffers, 2);  // a pixel centre on a rim, rounded otherwise in another stage
        EXPECT_LT(maxDepth, 1e-6f);
        // The spheres: the same shading code; the surface: the thickness summed in fixed point
        // (the sprites add half floats).
        EXPECT_LE(maxChannel, surface ? 3 : 1);
    }
    style.surface = false;
    // A sprite that may span more than kMaxSplatSide pixels (about 31 here): the sprites.
    OneParticle one;
    one.add(cam.target);
    renderer.setFluid(Backend::Cpu, one.view(), ColorField::Velocity, 1000.f, 0.08f);
    renderer.setParticleBounds(cam.target, cam.target);
    EXPECT_EQ(renderer.impostors(cam, style), Impostors::Sprites);
}

TEST(Render, ColorBarShowsTheMapAndLabelsItsValues) {
    context();
    constexpr int W = 320, H = 240;
    Renderer renderer(W, H);
    const Camera cam = Camera::orbit(CameraDesc{}, float(W) / H);
    FrameStyle style;
    style.rangeMin = 2.f;
    style.rangeMax = 7.f;
    style.barTitle = "pressure [Pa]";
    renderer.draw(cam, style);
    const Image img = renderer.readColor();
    const ColorBarLayout l = colorBarLayout(W, H, 2.f, 7.f);
    ASSERT_EQ(l.ticks.size(), 5u);
    const char* labels[5] = {"2", "3.25", "4.5", "5.75", "7"};
    for (int k = 0; k < 5; ++k) {
        EXPECT_EQ(l.ticks[k].label, labels[k]);
        EXPECT_FLOAT_EQ(l.ticks[k].value, 2.f + 1.25f * k);
    }
    EXPECT_FLOAT_EQ(l.ticks.front().y, float(l.y1));  // minimum at the bottom
    EXPECT_FLOAT_EQ(l.ticks.back().y, float(l.y0));
    const int xm = (l.x0 + l.x1) / 2;
    for (int y = l.y0 + 1; y < l.y1 - 1; y += 7) {
        const float f = (l.y1 - (y + 0.5f)) / float(l.y1 - l.y0);
        const Vec3 e = colormap(f) * 255.f;
        const uint8_t* p = img.pixel(xm, y);
        EXPECT_NEAR(p[0], e.x, 3) << "row " << y;
        EXPECT_NEAR(p[1], e.y, 3) << "row " << y;
        EXPECT_NEAR(p[2], e.z, 3) << "row " << y;
    }
    // Each label is drawn left of its tick: bright text pixels in a box there.
    for (const ColorBarTick& t : l.ticks) {
        int bright = 0;
        for (int y = int(t.y) - 4 * l.textScale; y <= int(t.y) + 4 * l.textScale; ++y)
            for (int x = l.x0 - 40 * l.textScale; x < l.x0 - 5 * l.textScale; ++x)
                bright += img.pixel(x, y)[0] > 200;
        EXPECT_GT(bright, 3) << t.label;
    }
}

TEST(Render, ImageComparisonCountsBadPixels) {
    Image a;
    a.width = a.height = 100;
    a.rgba.assign(100 * 100 * 4, 50);
    Image b = a;
    const Tolerance tol{10, 0.005};
    EXPECT_TRUE(compareImages(a, b, tol).passed);
    b.pixel(3, 4)[1] = 200;  // one bad pixel: 1e-4 of the image
    Comparison c = compareImages(a, b, tol);
    EXPECT_TRUE(c.passed);
    EXPECT_EQ(c.badPixels, 1);
    EXPECT_EQ(c.maxChannelDiff, 150);
    EXPECT_EQ(c.diff.pixel(3, 4)[0], 255);
    EXPECT_EQ(c.diff.pixel(3, 4)[1], 0);
    for (int x = 0; x < 100; ++x) b.pixel(x, 50)[2] = 61;  // 100 more, by 11 > 10
    c = compareImages(a, b, tol);
    EXPECT_FALSE(c.passed);
    EXPECT_EQ(c.badPixels, 101);
    EXPECT_TRUE(compareImages(a, b, Tolerance{11, 0.005}).passed);
    Image small = a;
    small.width = 50;
    EXPECT_FALSE(compareImages(small, a, tol).passed);
}

TEST(Render, DownsampleAveragesBlocks) {
    Image a;
    a.width = 4;
    a.height = 2;
    a.rgba.assign(4 * 2 * 4, 0);
    a.pixel(0, 0)[0] = 100;  // left block: (100 + 0 + 0 + 1) / 4 rounds to 25
    a.pixel(1, 1)[0] = 1;
    a.pixel(2, 0)[1] = a.pixel(3, 0)[1] = a.pixel(2, 1)[1] = a.pixel(3, 1)[1] = 200;
    const Image d = downsample(a, 2);
    ASSERT_EQ(d.width, 2);
    ASSERT_EQ(d.height, 1);
    EXPECT_EQ(d.pixel(0, 0)[0], 25);
    EXPECT_EQ(d.pixel(1, 0)[1], 200);
    EXPECT_EQ(d.pixel(1, 0)[0], 0);
}

// The encoders off the render path write what writePng on the render thread writes, byte for
// byte, every frame of a queue smaller than the frames in flight; an encoder's error reaches the
// render thread.
TEST(Render, FrameEncoderWritesWhatTheRenderThreadWould) {
    const std::string dir = test::tempDir("frame_encoder");
    std::vector<Image> frames;
    for (int f = 0; f < 12; ++f) {
        Image img;
        img.width = 96 + 2 * f;
        img.height = 40;
        img.rgba.resize(size_t(img.width) * img.height * 4);
        for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = uint8_t((i * (f + 3)) ^ (i >> 7));
        frames.push_back(img);
    }
    {
        FrameEncoder encoder(3, nullptr, 1);
        for (int f = 0; f < 12; ++f)
            encoder.submit(dir + "/async_" + std::to_string(f) + ".png",
                           std::make_shared<const Image>(frames[f]));
        encoder.finish();
    }
    for (int f = 0; f < 12; ++f) {
        writePng(dir + "/sync_" + std::to_string(f) + ".png", frames[f]);
        const std::string async = test::readText(dir + "/async_" + std::to_string(f) + ".png");
        EXPECT_FALSE(async.empty()) << f;
        EXPECT_EQ(async, test::readText(dir + "/sync_" + std::to_string(f) + ".png")) << f;
    }
    FrameEncoder failing(2, nullptr, 2);
    failing.submit(dir + "/no/such/folder/x.png", std::make_shared<const Image>(frames[0]));
    EXPECT_THROW(failing.finish(), Error);
}

TEST(RenderCli, GoldenFrameFromAStoredSnapshot) {
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string out = test::tempDir("render_golden");
    const std::string base = "render " + golden + "/scene.json --resume " + golden +
                             " --frames 1 --size 320x180 --backend cpu --quiet --overwrite --out " + out;
    std::string log;
    ASSERT_EQ(test::runOrilla(base + " --compare " + golden, &log), 0) << log;
    EXPECT_NE(log.find("compare frame_000000.png: ok"), std::string::npos) << log;
    EXPECT_TRUE(fs::exists(out + "/frames/frame_000000.png"));
    EXPECT_TRUE(fs::exists(out + "/params.json"));
    EXPECT_TRUE(fs::exists(out + "/render.json"));
    EXPECT_FALSE(fs::exists(out + "/compare"));
    EXPECT_NE(test::readText(out + "/render.json").find("\"passed\": true"), std::string::npos);
    // The same state coloured by pressure is a different image: exit 4 and the three images.
    ASSERT_EQ(test::runOrilla(base + " --color pressure --compare " + golden, &log), 4) << log;
    EXPECT_NE(log.find("DIFFERS"), std::string::npos) << log;
    for (const char* f : {"actual", "expected", "diff"})
        EXPECT_TRUE(fs::exists(out + "/compare/frame_000000_" + std::string(f) + ".png")) << f;
    const std::string info = test::readText(out + "/render.json");
    EXPECT_NE(info.find("\"differing\": 1"), std::string::npos) << info;
    EXPECT_NE(info.find("\"passed\": false"), std::string::npos) << info;
    // --update-golden writes the frames as the golden ones; comparing with them then passes.
    const std::string fresh = test::tempDir("render_new_golden");
    ASSERT_EQ(test::runOrilla(base + " --color pressure --compare " + fresh + " --update-golden", &log), 0)
        << log;
    EXPECT_EQ(readPng(fresh + "/frame_000000.png").rgba, readPng(out + "/frames/frame_000000.png").rgba);
    ASSERT_EQ(test::runOrilla(base + " --color pressure --compare " + fresh, &log), 0) << log;
    EXPECT_EQ(test::runOrilla(base + " --update-golden", &log), 2) << log;
    // A missing golden frame is a difference too, not a pass.
    const std::string empty = test::tempDir("render_empty_golden");
    EXPECT_EQ(test::runOrilla(base + " --compare " + empty, &log), 4) << log;
    EXPECT_NE(log.find("no golden frame"), std::string::npos) << log;
}

// The histogram of the colour-map positions (65 bins) of the pixels that lie on the map (lit
// spheres are the map times a lighting factor: compare chromaticity), normalised.
std::vector<double> colormapHistogram(const Image& img) {
    std::vector<double> h(65, 0.0);
    double total = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.pixel(x, y);
            const Vec3 c = makeVec3(p[0], p[1], p[2]);
            if (length(c) < 30) continue;
            int best = -1;
            float bestCos = 0.9995f;
            for (int k = 0; k <= 64; ++k) {
                const Vec3 m = colormap(k / 64.f);
                const float cosine = dot(c, m) / (length(c) * length(m));
                if (cosine > bestCos) bestCos = cosine, best = k;
            }
            if (best >= 0) h[best] += 1, total += 1;
        }
    for (double& v : h) v /= std::max(1.0, total);
    return h;
}

// Density and pressure exist only where a step evaluated them. The first frame of a render from
// a snapshot, and the t = 0 frame of a fresh one, colour the fluid as the frame after the next
// step does (one step later at 10^6 fps; the particles move a little, the colours' distribution
// stays): the colour field is evaluated before drawing, not read from arrays no step has filled
// (density 0 there: the whole fluid at the bottom of the map; L1 0.91 and 2 without the
// evaluation). Pressure is the same path; a snapshot keeps it, and PCISPH's first pressure of a
// column at rest is close to the 0 it starts from, so pressure cannot tell the two apart here.
TEST(RenderCli, DensityAndPressureColoursAtTheFirstFrame) {
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string dam = test::presetPath("dam_break") + " --set fluid.spacing=0.04";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {golden + "/scene.json --resume " + golden + " --color density", "snapshot, density"},
        {dam + " --color density --range 0,1200", "t = 0, density"},
    };
    for (const auto& [args, label] : cases) {
        const std::string out = test::tempDir("render_first_colours");
        std::string log;
        ASSERT_EQ(test::runOrilla("render " + args +
                                      " --frames 2 --fps 1000000 --size 320x180 --backend cpu"
                                      " --quiet --no-colorbar --out " +
                                      out,
                                  &log),
                  0)
            << label << "\n"
            << log;
        const std::vector<double> first = colormapHistogram(readPng(out + "/frames/frame_000000.png"));
        const std::vector<double> second = colormapHistogram(readPng(out + "/frames/frame_000001.png"));
        double l1 = 0;
        for (size_t k = 0; k < first.size(); ++k) l1 += std::abs(first[k] - second[k]);
        EXPECT_LT(l1, 0.3) << label << ": the colour distributions differ (L1 " << l1 << " of at most 2)";
    }
}

// The overlay panel scales with the frame (the same fraction of it at 320x180 and 960x540) and
// sits beside the tank, not over it: the pixels the overlay changes lie outside the box of the
// pixels the scene covers without it (the colour bar, on the right, left out).
TEST(RenderCli, OverlayScalesWithTheFrameAndLeavesTheTankClear) {
    if (!render::Overlay::available()) GTEST_SKIP() << "built without Dear ImGui";
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    struct Box2 {
        int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
        void add(int x, int y) {
            x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
        }
    };
    double panelFraction[2] = {0, 0};
    const char* sizes[2] = {"320x180", "960x540"};
    for (int i = 0; i < 2; ++i) {
        const std::string out = test::tempDir("render_overlay"), plain = test::tempDir("render_no_overlay");
        const std::string base = "render " + golden + "/scene.json --resume " + golden +
                                 " --frames 1 --size " + sizes[i] +
                                 " --backend cpu --quiet --no-colorbar --out ";
        std::string log;
        ASSERT_EQ(test::runOrilla(base + out + " --overlay", &log), 0) << log;
        ASSERT_EQ(test::runOrilla(base + plain, &log), 0) << log;
        const Image a = readPng(out + "/frames/frame_000000.png"),
                    b = readPng(plain + "/frames/frame_000000.png");
        const uint8_t* background = b.pixel(0, b.height - 1);
        Box2 panel, scene;
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x) {
                const uint8_t *p = a.pixel(x, y), *q = b.pixel(x, y);
                if (p[0] != q[0] || p[1] != q[1] || p[2] != q[2]) panel.add(x, y);
                if (q[0] != background[0] || q[1] != background[1] || q[2] != background[2]) scene.add(x, y);
            }
        ASSERT_GE(panel.x1, 0) << sizes[i] << ": no overlay drawn";
        ASSERT_GE(scene.x1, 0);
        const bool overlaps =
            panel.x0 <= scene.x1 && scene.x0 <= panel.x1 && panel.y0 <= scene.y1 && scene.y0 <= panel.y1;
        EXPECT_FALSE(overlaps) << sizes[i] << ": panel " << panel.x0 << "," << panel.y0 << ".." << panel.x1
                               << "," << panel.y1 << " over the scene " << scene.x0 << "," << scene.y0 << ".."
                               << scene.x1 << "," << scene.y1;
        panelFraction[i] = double(panel.x1 - panel.x0 + 1) * (panel.y1 - panel.y0 + 1) / (a.width * a.height);
    }
    EXPECT_NEAR(panelFraction[0] / panelFraction[1], 1.0, 0.25)
        << "the panel covers " << panelFraction[0] << " of the small frame, " << panelFraction[1]
        << " of the large";
}

TEST(RenderCli, CudaBackendRendersThroughInterop) {
    // GPU nodes only: the stored snapshot on the CUDA backend. With the GL device being the CUDA
    // device the vertex buffer is written by the pack kernel through CUDA-GL interop, and the frame
    // matches the golden one (rendered by llvmpipe from the CPU path).
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string out = test::tempDir("render_interop");
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                              " --frames 1 --size 320x180 --backend cuda --quiet --out " + out +
                              " --compare " + golden, &log), 0) << log;
    const std::string info = test::readText(out + "/render.json");
    if (context().software())
        EXPECT_NE(info.find("\"interop\": false"), std::string::npos) << info;
    else
        EXPECT_NE(info.find("\"interop\": true"), std::string::npos) << info;
}

TEST(RenderCli, SurfaceModeDrawsWater) {
    // The screen-space surface over the stored snapshot: a body of blue (absorbing) water where the
    // spheres mode draws viridis colours, and a sane frame (no NaN-black holes in the fluid).
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string out = test::tempDir("render_surface");
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                              " --frames 1 --size 320x180 --backend cpu --quiet --surface --out " + out, &log), 0) << log;
    // Pixels that lie on the colour map (lit spheres are the map times a lighting factor, so
    // compare chromaticity: the colour's direction).
    auto onColormap = [](const uint8_t* p) {
        const Vec3 c = makeVec3(p[0], p[1], p[2]);
        if (length(c) < 60) return false;
        for (int k = 0; k <= 64; ++k) {
            const Vec3 m = colormap(k / 64.f);
            if (dot(c, m) / (length(c) * length(m)) > 0.9995f) return true;
        }
        return false;
    };
    auto count = [&](const Image& img, long* water, long* mapped) {
        *water = *mapped = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const uint8_t* p = img.pixel(x, y);
                *water += p[2] > p[0] + 40 && p[2] > 90;
                *mapped += onColormap(p);
            }
    };
    long water = 0, mapped = 0;
    count(readPng(golden + "/frame_000000.png"), &water, &mapped);
    EXPECT_GT(mapped, 4000) << "the spheres frame is coloured by the map";
    count(readPng(out + "/frames/frame_000000.png"), &water, &mapped);
    EXPECT_GT(water, 1500) << "water pixels";
    EXPECT_LT(mapped, 2000) << "the surface frame is not coloured by the map";
}

// The surface mode's golden frame (tests/golden/dam_break_surface: the dam_break_small snapshot,
// its `args` --surface): water, spray and the refracted tank within the goldens' tolerance; red
// water instead fails it.
TEST(RenderCli, SurfaceGoldenFrame) {
    const std::string golden = test::sourcePath("tests/golden/dam_break_surface");
    auto render = [&](const std::string& extra, std::string* log) {
        const std::string out = test::tempDir("golden_surface");
        return test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                                   " --frames 1 --size 320x180 --backend cpu --quiet --surface --overwrite --out " +
                                   out + " --compare " + golden + extra,
                               log);
    };
    std::string log;
    ASSERT_EQ(render("", &log), 0) << log;
    EXPECT_NE(log.find("compare frame_000000.png: ok"), std::string::npos) << log;
    EXPECT_EQ(render(" --set 'render.water_color=[0.45,0.05,0.05]'", &log), 4) << log;
}

TEST(RenderCli, SprayIsDrawnWhiteOutsideTheSurface) {
    // The dam break's column and one particle alone in the air: in surface mode the lone particle
    // (rho / rho0 = 0.18 < render.spray) is a white droplet and the only thing render.spray=0
    // changes; the column (no particle of it below the threshold at t = 0) is the same frame.
    const std::string dir = test::tempDir("render_spray");
    std::string scene = test::readText(test::presetPath("dam_break"));
    const std::string blocks = "\"fluid_blocks\": [";
    scene.replace(scene.find(blocks), blocks.size(),
                  blocks + "{\"min\": [0.7, 0.18, 0.4], \"max\": [0.73, 0.21, 0.43]},");
    {
        std::ofstream(dir + "/scene.json") << scene;
    }
    auto frame = [&](const std::string& name, const std::string& spray) {
        std::string log;
        EXPECT_EQ(test::runOrilla("render " + dir + "/scene.json --set fluid.spacing=0.03 --frames 1"
                                  " --size 320x180 --backend cpu --quiet --surface --no-colorbar"
                                  " --set render.spray=" + spray + " --out " + dir + "/" + name, &log), 0)
            << log;
        return readPng(dir + "/" + name + "/frames/frame_000000.png");
    };
    const Image spray = frame("spray", "0.35"), none = frame("none", "0");
    long changed = 0, white = 0;
    int brightest = 0;
    int x0 = spray.width, x1 = -1, y0 = spray.height, y1 = -1;
    for (int y = 0; y < spray.height; ++y)
        for (int x = 0; x < spray.width; ++x) {
            const uint8_t *p = spray.pixel(x, y), *q = none.pixel(x, y);
            int d = 0;
            for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(p[c] - q[c]));
            if (d <= 8) continue;  // the column's thickness summed in another order: 1 at most
            ++changed;
            // White, shaded: grey to white, not the water's blue (its rim darkens with the light).
            const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
            white += hi > 90 && hi - lo < 40;
            brightest = std::max(brightest, lo);
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    std::printf("spray: %ld pixels changed, %ld of them grey to white (the brightest %d), in a %dx%d box\n",
                changed, white, brightest, x1 - x0 + 1, y1 - y0 + 1);
    EXPECT_GT(changed, 3) << "the droplet is drawn";
    EXPECT_EQ(white, changed) << "as white";
    EXPECT_GT(brightest, 200);
    EXPECT_LE(x1 - x0, 12) << "and nothing but the droplet changes";
    EXPECT_LE(y1 - y0, 12);
}

TEST(RenderCli, SurfaceTintedByTheFieldWithItsBar) {
    // render.surface_field: the water scatters the colour map of the field along each ray, with
    // the colour bar. Over the water's pixels, the tinted frame's red + green follows the spheres
    // frame's (each particle in its colour of the map; measured correlation 0.60), the plain
    // water's does not (0.05).
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    auto frame = [&](const std::string& name, const std::string& args) {
        const std::string out = test::tempDir("surface_field_" + name);
        std::string log;
        EXPECT_EQ(test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                                  " --frames 1 --size 320x180 --backend cpu --quiet --color pressure"
                                  " --out " + out + " " + args, &log), 0) << log;
        return readPng(out + "/frames/frame_000000.png");
    };
    const Image spheres = frame("spheres", "--no-colorbar"), plain = frame("plain", "--surface"),
                tinted = frame("tinted", "--surface --no-colorbar --set render.surface_field=true"),
                barred = frame("barred", "--surface --set render.surface_field=true");
    std::vector<std::pair<int, int>> water;  // the plain frame's blue pixels
    for (int y = 0; y < plain.height; ++y)
        for (int x = 0; x < plain.width; ++x) {
            const uint8_t* p = plain.pixel(x, y);
            if (p[2] > p[0] + 40 && p[2] > 90) water.emplace_back(x, y);
        }
    ASSERT_GT(water.size(), 1500u);
    auto correlation = [&](const Image& a, const Image& b) {
        double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
        for (auto [x, y] : water) {
            const double u = a.pixel(x, y)[0] + a.pixel(x, y)[1], v = b.pixel(x, y)[0] + b.pixel(x, y)[1];
            sa += u, sb += v, saa += u * u, sbb += v * v, sab += u * v;
        }
        const double n = double(water.size());
        return (sab - sa * sb / n) / std::sqrt((saa - sa * sa / n) * (sbb - sb * sb / n));
    };
    const double tint = correlation(tinted, spheres), none = correlation(plain, spheres);
    std::printf("red + green against the spheres' over %zu water pixels: tinted %.2f, plain %.2f\n",
                water.size(), tint, none);
    EXPECT_GT(tint, 0.4);
    EXPECT_LT(none, 0.2);
    // The colour bar's yellow end at the right edge: drawn with the tint, not over plain water.
    auto barPixels = [](const Image& img) {
        long k = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = img.width * 3 / 4; x < img.width; ++x) {
                const uint8_t* p = img.pixel(x, y);
                k += p[1] > 200 && p[0] > 200 && p[2] < 80;
            }
        return k;
    };
    EXPECT_GT(barPixels(barred), 20);
    EXPECT_EQ(barPixels(plain), 0);
}

TEST(RenderCli, SurfaceReflectsTheEnvironmentMap) {
    // render.environment: the water reflects an equirectangular image (its top row the zenith).
    // The dam break's water faces up, so a map red above the horizon and green below makes the
    // water redder than the same map upside down (measured on llvmpipe: mean red - green over
    // the water pixels -53.6 against -59.1, and -57.6 with the sky gradient). Pixels without
    // water keep the look they had; a missing or undecodable map is an error naming the key.
    const std::string golden = test::sourcePath("tests/golden/dam_break_small");
    const std::string dir = test::tempDir("environment_maps");
    auto map = [&](const std::string& name, bool redAbove) {
        Image img;
        img.width = 64, img.height = 32;
        img.rgba.resize(size_t(img.width) * img.height * 4);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const bool red = (y < img.height / 2) == redAbove;
                uint8_t* p = img.pixel(x, y);
                p[0] = red ? 255 : 30, p[1] = red ? 30 : 200, p[2] = 30, p[3] = 255;
            }
        const std::string path = dir + "/" + name + ".png";
        writePng(path, img);
        return path;
    };
    auto frame = [&](const std::string& name, const std::string& args, int* rc = nullptr,
                     std::string* log = nullptr) {
        const std::string out = test::tempDir("environment_" + name);
        std::string text;
        const int code = test::runOrilla("render " + golden + "/scene.json --resume " + golden +
                                             " --frames 1 --size 320x180 --backend cpu --quiet --surface"
                                             " --out " +
                                             out + " " + args,
                                         &text);
        if (rc) {
            *rc = code;
            *log = text;
            EXPECT_FALSE(fs::exists(out + "/run.json")) << "outputs of a failed render";
            return Image{};
        }
        EXPECT_EQ(code, 0) << text;
        return readPng(out + "/frames/frame_000000.png");
    };
    const Image plain = frame("plain", ""),
                redAbove = frame("red_above", "--set render.environment=" + map("red_above", true)),
                greenAbove = frame("green_above", "--set render.environment=" + map("green_above", false));
    std::vector<std::pair<int, int>> water;  // the plain frame's blue pixels
    long otherChanged = 0;
    for (int y = 0; y < plain.height; ++y)
        for (int x = 0; x < plain.width; ++x) {
            const uint8_t *p = plain.pixel(x, y), *q = redAbove.pixel(x, y);
            if (p[2] > p[0] + 40 && p[2] > 90)
                water.emplace_back(x, y);
            else
                otherChanged +=
                    std::abs(p[0] - q[0]) > 8 || std::abs(p[1] - q[1]) > 8 || std::abs(p[2] - q[2]) > 8;
        }
    ASSERT_GT(water.size(), 1500u);
    auto redness = [&](const Image& img) {
        double sum = 0;
        for (auto [x, y] : water) sum += int(img.pixel(x, y)[0]) - int(img.pixel(x, y)[1]);
        return sum / double(water.size());
    };
    std::printf(
        "mean red - green over %zu water pixels: red above %.1f, green above %.1f, sky %.1f; "
        "%ld other pixels changed\n",
        water.size(), redness(redAbove), redness(greenAbove), redness(plain), otherChanged);
    EXPECT_GT(redness(redAbove) - redness(greenAbove), 3.0);
    EXPECT_GT(redness(redAbove), redness(plain));
    // The water's rim (a pixel outside the plain frame's blue test) may reflect too: a few.
    EXPECT_LT(otherChanged, long(water.size() / 20));

    int rc = 0;
    std::string log;
    frame("missing", "--set render.environment=" + dir + "/none.png", &rc, &log);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("render/environment"), std::string::npos) << log;
    EXPECT_NE(log.find("none.png"), std::string::npos) << log;
    writeFileAtomic(dir + "/broken.png", "not an image");
    frame("broken", "--set render.environment=" + dir + "/broken.png", &rc, &log);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("render.environment"), std::string::npos) << log;
    EXPECT_NE(log.find("broken.png"), std::string::npos) << log;
}

TEST(RenderCli, FramesAtTheFrameRateAndBadInput) {
    const std::string out = test::tempDir("render_frames");
    std::string log;
    const std::string scene = test::presetPath("dam_break");
    ASSERT_EQ(test::runOrilla("render " + scene + " --set fluid.spacing=0.04 --time 0.05 --fps 40"
                              " --size 64x48 --overlay --backend cpu --quiet --out " + out, &log), 0) << log;
    // t = 0, 0.025, 0.05: three frames, and nothing half-written.
    int frames = 0;
    for (const auto& e : fs::directory_iterator(out + "/frames")) {
        EXPECT_EQ(e.path().extension(), ".png") << e.path();
        ++frames;
    }
    EXPECT_EQ(frames, 3);
    const Image img = readPng(out + "/frames/frame_000002.png");
    EXPECT_EQ(img.width, 64);
    EXPECT_EQ(img.height, 48);
    // Encoded on worker threads: the bytes writePng makes of the same pixels.
    for (int k = 0; k < 3; ++k) {
        const std::string frame = out + "/frames/frame_00000" + std::to_string(k) + ".png";
        writePng(out + "/again.png", readPng(frame));
        EXPECT_EQ(test::readText(frame), test::readText(out + "/again.png")) << frame;
    }
    fs::remove(out + "/again.png");

    const std::string bad = test::tempDir("render_bad");
    EXPECT_EQ(test::runOrilla("render " + scene + " --size 10x10 --out " + bad + "/a", &log), 2);
    EXPECT_NE(log.find("--size: expected WxH"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("render " + scene + " --color vorticity --out " + bad + "/a", &log), 2);
    EXPECT_NE(log.find("colour field 'vorticity'"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("render " + scene + " --set output.color=speed --out " + bad + "/a", &log), 1);
    EXPECT_NE(log.find("/output/color"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("render " + scene + " --compare " + bad + "/nope --out " + bad + "/a", &log), 1);
    EXPECT_NE(log.find("not a folder of golden frames"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("render " + scene + " --frames 2 --time 1 --out " + bad + "/a", &log), 2);
    EXPECT_EQ(test::runOrilla("render " + scene + " --tolerance 300 --out " + bad + "/a", &log), 2);
    EXPECT_FALSE(fs::exists(bad + "/a"));
}

namespace {

long countFrames(const std::string& framesDir) {
    long n = 0;
    for (const auto& e : fs::directory_iterator(framesDir)) n += e.path().extension() == ".png";
    return n;
}

std::string frameFile(const std::string& out, long k) {
    char name[48];
    std::snprintf(name, sizeof(name), "/frames/frame_%06ld.png", k);
    return out + name;
}

}  // namespace

// Ctrl-C during a render: exit 130, every frame rendered so far kept and in the video, which plays
// (decoded to its end) and lasts exactly its frames; --resume continues the numbering and the video,
// and the frames are those of an uninterrupted render. Nothing rendered is replaced without
// --overwrite.
TEST(RenderCli, InterruptedRenderKeepsItsFramesAndResumes) {
    if (!VideoWriter::available()) GTEST_SKIP() << "built without FFmpeg's libraries";
    const std::string out = test::tempDir("render_interrupt");
    const std::string scene = test::presetPath("dam_break");
    const std::string common = " --set fluid.spacing=0.04 --fps 100 --backend cpu --quiet";
    std::string log;
    const int rc = test::interruptOrilla(
        "render " + scene + common + " --time 100 --size 64x48 --video " + out + "/v.mp4 --out " + out,
        frameFile(out, 3), &log);
    ASSERT_EQ(rc, 130) << log;
    const long rendered = countFrames(out + "/frames");
    ASSERT_GE(rendered, 4);
    for (long k = 0; k < rendered; ++k) EXPECT_TRUE(fs::exists(frameFile(out, k))) << k;
    test::VideoProbe v = test::probeVideo(out + "/v.mp4");
    ASSERT_TRUE(v.available);
    EXPECT_EQ(v.error, "") << log;
    EXPECT_EQ(v.decodedFrames, rendered) << "every rendered frame is in the video";
    EXPECT_NEAR(v.seconds, rendered / 100.0, 1e-6) << "the last frame lasts 1/fps too";
    EXPECT_TRUE(v.indexFirst) << "faststart: the index before the media";
    EXPECT_FALSE(fs::exists(out + "/v.mp4.tmp"));
    EXPECT_NE(test::readText(out + "/run.json").find("\"interrupted\""), std::string::npos);
    const std::string info = test::readText(out + "/render.json");
    EXPECT_NE(info.find("\"status\": \"interrupted\""), std::string::npos) << info;
    EXPECT_NE(info.find("\"frames\": " + std::to_string(rendered)), std::string::npos) << info;

    // A fresh render into the folder would replace the frames: refused, nothing touched.
    EXPECT_EQ(test::runOrilla("render " + scene + common + " --frames 1 --size 64x48 --out " + out, &log), 2);
    EXPECT_NE(log.find("--overwrite"), std::string::npos) << log;
    EXPECT_EQ(countFrames(out + "/frames"), rendered);
    // Continuing at another rate would mix two animations in one numbering.
    EXPECT_EQ(test::runOrilla("render " + scene +
                                  " --set fluid.spacing=0.04 --fps 50 --backend cpu --quiet"
                                  " --frames 1 --resume " +
                                  out,
                              &log),
              2);
    EXPECT_NE(log.find("--fps"), std::string::npos) << log;

    // --resume goes on from frame `rendered`, size, rate and video from render.json.
    ASSERT_EQ(test::runOrilla("render " + scene + common + " --frames 3 --resume " + out, &log), 0) << log;
    const long total = rendered + 3;
    EXPECT_EQ(countFrames(out + "/frames"), total);
    v = test::probeVideo(out + "/v.mp4");
    EXPECT_EQ(v.error, "");
    EXPECT_EQ(v.decodedFrames, total);
    EXPECT_NEAR(v.seconds, total / 100.0, 1e-6);
    EXPECT_NE(test::readText(out + "/render.json").find("\"status\": \"completed\""), std::string::npos);

    // The same frames as one uninterrupted render (the snapshot resumes bit-identically).
    const std::string ref = test::tempDir("render_uninterrupted");
    ASSERT_EQ(test::runOrilla("render " + scene + common + " --frames " + std::to_string(total) +
                                  " --size 64x48 --out " + ref,
                              &log),
              0)
        << log;
    for (long k = 0; k < total; ++k)
        EXPECT_EQ(readPng(frameFile(out, k)).rgba, readPng(frameFile(ref, k)).rgba) << "frame " << k;

    // Ctrl-C on `orilla render ... | tee log` ends the reader of its output too: the messages
    // after it are lost, the video is still finished.
    const std::string piped = test::tempDir("render_interrupt_piped");
    ASSERT_EQ(
        test::interruptOrillaAfterClosingItsOutput("render " + scene +
                                                       " --set fluid.spacing=0.04 --fps 100"
                                                       " --backend cpu --time 100 --size 64x48 --video " +
                                                       piped + "/v.mp4 --out " + piped,
                                                   frameFile(piped, 2)),
        130);
    EXPECT_EQ(test::probeVideo(piped + "/v.mp4").decodedFrames, countFrames(piped + "/frames"));
    EXPECT_FALSE(fs::exists(piped + "/v.mp4.tmp"));

    // --overwrite starts over.
    ASSERT_EQ(test::runOrilla("render " + scene + common + " --frames 2 --size 64x48 --overwrite --video " +
                                  out + "/v.mp4 --out " + out,
                              &log),
              0)
        << log;
    EXPECT_EQ(countFrames(out + "/frames"), 2);
    EXPECT_EQ(test::probeVideo(out + "/v.mp4").decodedFrames, 2);
}

// Simulate once, render many: `orilla run` with snapshots at the video rate, then `render --from`
// draws them without simulating; the frames are a direct render's (within the golden tolerance;
// they are bit-identical here), and another field renders from the same run.
TEST(RenderCli, RenderFromARunsSnapshots) {
    const std::string scene = test::presetPath("dam_break") + " --set fluid.spacing=0.04";
    const std::string run = test::tempDir("render_from_run"), from = test::tempDir("render_from"),
                      direct = test::tempDir("render_direct");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + scene +
                                  " --set output.snapshot_every=0.025 --time 0.05 --backend cpu --quiet"
                                  " --out " +
                                  run,
                              &log),
              0)
        << log;
    ASSERT_EQ(test::runOrilla("render " + run + "/params.json --from " + run +
                                  " --size 64x48 --fps 40 --backend cpu"
                                  " --quiet --out " +
                                  from,
                              &log),
              0)
        << log;
    ASSERT_EQ(test::runOrilla("render " + scene +
                                  " --time 0.05 --fps 40 --size 64x48 --backend cpu --quiet --out " + direct,
                              &log),
              0)
        << log;
    EXPECT_EQ(countFrames(from + "/frames"), 3);
    EXPECT_EQ(countFrames(direct + "/frames"), 3);
    for (long k = 0; k < 3; ++k) {
        const Comparison c =
            compareImages(readPng(frameFile(from, k)), readPng(frameFile(direct, k)), Tolerance{});
        EXPECT_TRUE(c.passed) << "frame " << k << ": " << 100 * c.badFraction << " %";
    }
    EXPECT_FALSE(fs::exists(from + "/metrics.csv")) << "nothing simulated";
    ASSERT_EQ(test::runOrilla("render " + run + "/params.json --from " + run +
                                  " --size 64x48 --color density"
                                  " --frames 2 --backend cpu --quiet --overwrite --out " +
                                  from,
                              &log),
              0)
        << log;
    EXPECT_EQ(countFrames(from + "/frames"), 2);
    EXPECT_EQ(
        test::runOrilla("render " + run + "/params.json --from " + run + " --time 1 --out " + from, &log), 2);
}

TEST(RenderCli, VideoIsAnMp4OrAClearNote) {
    const std::string out = test::tempDir("render_video");
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + test::presetPath("dam_break") +
                              " --set fluid.spacing=0.04 --frames 4 --size 64x48 --backend cpu --quiet"
                              " --video " + out + "/v.mp4 --out " + out, &log), 0) << log;
    if (!VideoWriter::available()) {
        EXPECT_NE(log.find("built without FFmpeg"), std::string::npos) << log;
        EXPECT_FALSE(fs::exists(out + "/v.mp4"));
        return;
    }
    const std::string mp4 = test::readText(out + "/v.mp4");
    ASSERT_GT(mp4.size(), 100u);
    EXPECT_EQ(mp4.substr(4, 4), "ftyp");  // an ISO media file ...
    EXPECT_NE(mp4.find("moov"), std::string::npos);  // ... that was finished (index written)
    EXPECT_NE(mp4.find("avc1"), std::string::npos) << "not H.264";
    EXPECT_FALSE(fs::exists(out + "/v.mp4.tmp"));
    const test::VideoProbe v = test::probeVideo(out + "/v.mp4");
    EXPECT_EQ(v.error, "");
    EXPECT_EQ(v.decodedFrames, 4);
    EXPECT_NEAR(v.seconds, 4 / 30.0, 1e-6);  // the scene's 30 fps, the last frame included
    EXPECT_TRUE(v.indexFirst);
    EXPECT_EQ(v.width, 64);
    EXPECT_EQ(v.height, 48);
    // An extension the writer cannot write: a usage error before anything is simulated.
    const std::string bad = test::tempDir("render_video_bad");
    EXPECT_EQ(test::runOrilla("render " + test::presetPath("dam_break") + " --video " + bad +
                                  "/v.avi --out " + bad + "/a",
                              &log),
              2);
    EXPECT_NE(log.find("only .mp4"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(bad + "/a"));
}

// A keyframed camera (docs/scene-format.md, "camera"): its first key is the scene's camera, so
// frame 0 is the static camera's frame byte for byte (llvmpipe renders bit-identically), and the
// later frames move away from it. params.json carries the path: a render resumed from it, and
// one of a run's snapshots (--from, at the snapshots' times), draw the same camera. orbit_speed
// turns a static camera the same way.
TEST(RenderCli, KeyframedCameraStartsAtTheStaticFrameAndMoves) {
    const std::string scene = test::presetPath("dam_break") + " --set fluid.spacing=0.04";
    const std::string common = " --time 0.05 --fps 40 --size 64x48 --backend cpu --quiet";
    const std::string keys =
        R"( --set 'camera.keyframes=[{"time": 0}, {"time": 0.05, "azimuth": 30, "elevation": 60, "distance": 2}]')";
    const std::string still = test::tempDir("camera_static"), keyed = test::tempDir("camera_keyed"),
                      orbit = test::tempDir("camera_orbit");
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + scene + common + " --out " + still, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("render " + scene + keys + common + " --out " + keyed, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("render " + scene + " --set camera.orbit_speed=300" + common + " --out " + orbit, &log),
              0)
        << log;
    ASSERT_EQ(countFrames(keyed + "/frames"), 3);
    EXPECT_EQ(test::readText(frameFile(keyed, 0)), test::readText(frameFile(still, 0)));
    EXPECT_EQ(test::readText(frameFile(orbit, 0)), test::readText(frameFile(still, 0)));
    for (long k = 1; k < 3; ++k) {
        SCOPED_TRACE(k);
        EXPECT_NE(readPng(frameFile(keyed, k)).rgba, readPng(frameFile(still, k)).rgba);
        EXPECT_NE(readPng(frameFile(orbit, k)).rgba, readPng(frameFile(still, k)).rgba);
        const Comparison c = compareImages(readPng(frameFile(keyed, k)), readPng(frameFile(still, k)), Tolerance{});
        EXPECT_FALSE(c.passed) << "the keyed camera moved too little: " << 100 * c.badFraction << " %";
    }
    EXPECT_NE(readPng(frameFile(keyed, 2)).rgba, readPng(frameFile(keyed, 1)).rgba);

    // params.json holds the path ...
    const Json params = Json::parse(test::readText(keyed + "/params.json"));
    ASSERT_TRUE(params["camera"].contains("keyframes")) << params["camera"].dump();
    ASSERT_EQ(params["camera"]["keyframes"].size(), 2u);
    EXPECT_EQ(params["camera"]["keyframes"][1]["azimuth"], 30);
    EXPECT_EQ(params["camera"]["keyframes"][1]["time"], 0.05);
    // ... so that a render continued from it draws the uninterrupted render's frames.
    const std::string resumed = test::tempDir("camera_resumed");
    ASSERT_EQ(test::runOrilla("render " + keyed + "/params.json --frames 2 --fps 40 --size 64x48 --backend cpu"
                              " --quiet --out " + resumed, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("render " + resumed + "/params.json --frames 1 --fps 40 --size 64x48 --backend cpu"
                              " --quiet --resume " + resumed, &log), 0) << log;
    ASSERT_EQ(countFrames(resumed + "/frames"), 3);
    for (long k = 0; k < 3; ++k)
        EXPECT_EQ(readPng(frameFile(resumed, k)).rgba, readPng(frameFile(keyed, k)).rgba) << "frame " << k;

    // --from: the camera at each snapshot's time.
    const std::string run = test::tempDir("camera_run"), from = test::tempDir("camera_from");
    ASSERT_EQ(test::runOrilla("run " + scene + keys +
                              " --set output.snapshot_every=0.025 --time 0.05 --backend cpu --quiet --out " + run,
                              &log), 0) << log;
    ASSERT_EQ(test::runOrilla("render " + run + "/params.json --from " + run +
                              " --size 64x48 --fps 40 --backend cpu --quiet --out " + from, &log), 0) << log;
    ASSERT_EQ(countFrames(from + "/frames"), 3);
    for (long k = 0; k < 3; ++k) {
        const Comparison c = compareImages(readPng(frameFile(from, k)), readPng(frameFile(keyed, k)), Tolerance{});
        EXPECT_TRUE(c.passed) << "frame " << k << ": " << 100 * c.badFraction << " %";
    }
    EXPECT_FALSE(compareImages(readPng(frameFile(from, 2)), readPng(frameFile(still, 2)), Tolerance{}).passed);
}

// Named views: each frame drawn once per view into frames/<view>/ and a video per view; a view's
// frame is the frame of a scene whose camera is the view's; --resume continues every view,
// --overwrite replaces them, --compare and --update-golden work per view.
TEST(RenderCli, NamedViewsRenderInOnePass) {
    const std::string scene = test::presetPath("dam_break") + " --set fluid.spacing=0.04";
    const std::string common = " --fps 40 --size 64x48 --backend cpu --quiet";
    const std::string views =
        R"( --set 'views=[{"name": "side", "azimuth": -90, "elevation": 5}, )"
        R"({"name": "fly", "keyframes": [{"time": 0}, {"time": 0.05, "azimuth": 40, "distance": 1.5}]}]')";
    const bool video = VideoWriter::available();
    const std::string out = test::tempDir("views"), side = test::tempDir("views_side"),
                      keyed = test::tempDir("views_keyed"), golden = test::tempDir("views_golden");
    auto frameName = [](long k) {
        char name[32];
        std::snprintf(name, sizeof(name), "frame_%06ld.png", k);
        return std::string(name);
    };
    std::string log;
    ASSERT_EQ(test::runOrilla("render " + scene + views + common + " --frames 2 --video " + out + "/v.mp4 --out " + out,
                              &log), 0) << log;
    EXPECT_FALSE(fs::exists(out + "/frames/frame_000000.png"));
    EXPECT_EQ(countFrames(out + "/frames/side"), 2);
    EXPECT_EQ(countFrames(out + "/frames/fly"), 2);
    if (video) {
        for (const char* v : {"side", "fly"}) {
            const test::VideoProbe p = test::probeVideo(out + "/v_" + v + ".mp4");
            EXPECT_EQ(p.error, "") << v;
            EXPECT_EQ(p.decodedFrames, 2) << v;
        }
        EXPECT_FALSE(fs::exists(out + "/v.mp4"));
    }
    const Json info = Json::parse(test::readText(out + "/render.json"));
    EXPECT_EQ(info["views"], Json::array({"side", "fly"}));
    // A view is the scene seen by its camera.
    ASSERT_EQ(test::runOrilla("render " + scene + " --set camera.azimuth=-90 --set camera.elevation=5" + common +
                              " --frames 2 --out " + side, &log), 0) << log;
    ASSERT_EQ(test::runOrilla("render " + scene +
                              R"( --set 'camera.keyframes=[{"time": 0}, {"time": 0.05, "azimuth": 40, "distance": 1.5}]')" +
                              common + " --frames 3 --out " + keyed, &log), 0) << log;
    for (long k = 0; k < 2; ++k) {
        EXPECT_EQ(test::readText(out + "/frames/side/" + frameName(k)), test::readText(frameFile(side, k))) << k;
        EXPECT_EQ(readPng(out + "/frames/fly/" + frameName(k)).rgba, readPng(frameFile(keyed, k)).rgba) << k;
    }
    EXPECT_NE(readPng(out + "/frames/side/" + frameName(1)).rgba, readPng(out + "/frames/fly/" + frameName(1)).rgba);
    // Continued: every view, the numbering and the videos go on.
    ASSERT_EQ(test::runOrilla("render " + out + "/params.json --frames 1" + common + " --resume " + out, &log), 0)
        << log;
    EXPECT_EQ(countFrames(out + "/frames/side"), 3);
    EXPECT_EQ(countFrames(out + "/frames/fly"), 3);
    EXPECT_EQ(readPng(out + "/frames/fly/" + frameName(2)).rgba, readPng(frameFile(keyed, 2)).rgba);
    if (video) {
        EXPECT_EQ(test::probeVideo(out + "/v_fly.mp4").decodedFrames, 3);
    }
    // Not without --overwrite; a view missing frames is not continued.
    EXPECT_EQ(test::runOrilla("render " + scene + views + common + " --frames 1 --out " + out, &log), 2) << log;
    fs::remove(out + "/frames/side/" + frameName(2));
    EXPECT_EQ(test::runOrilla("render " + out + "/params.json --frames 1" + common + " --resume " + out, &log), 2)
        << log;
    EXPECT_NE(log.find("frames/fly holds 3 frames"), std::string::npos) << log;
    // A render without views into the folder: its frames are in the way too.
    EXPECT_EQ(test::runOrilla("render " + scene + common + " --frames 1 --out " + out, &log), 2) << log;
    ASSERT_EQ(test::runOrilla("render " + scene + views + common + " --frames 1 --overwrite --out " + out, &log), 0)
        << log;
    EXPECT_EQ(countFrames(out + "/frames/side"), 1);
    EXPECT_EQ(countFrames(out + "/frames/fly"), 1);
    // Golden frames per view.
    ASSERT_EQ(test::runOrilla("render " + scene + views + common + " --frames 1 --overwrite --compare " + golden +
                              " --update-golden --out " + out, &log), 0) << log;
    EXPECT_TRUE(fs::exists(golden + "/side/" + frameName(0)));
    EXPECT_TRUE(fs::exists(golden + "/fly/" + frameName(0)));
    ASSERT_EQ(test::runOrilla("render " + scene + views + common + " --frames 1 --overwrite --compare " + golden +
                              " --out " + out, &log), 0) << log;
    fs::copy_file(golden + "/side/" + frameName(0), golden + "/fly/" + frameName(0),
                  fs::copy_options::overwrite_existing);
    EXPECT_EQ(test::runOrilla("render " + scene + views + common + " --frames 1 --overwrite --compare " + golden +
                              " --out " + out, &log), 4) << log;
    EXPECT_TRUE(fs::exists(out + "/compare/fly/frame_000000_diff.png"));
    EXPECT_FALSE(fs::exists(out + "/compare/side"));
}
