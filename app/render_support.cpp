#include "app/render_support.h"

#include <cmath>
#include <utility>
#include <vector>

#include "sim/core/memory.h"

namespace orilla::app {

// Boundary samples on the host with their fluid-side normals (the gradient of the signed distance
// of their own boundary's surface), for the renderer's wall culling.
BoundarySamples boundarySamples(Simulation& sim) {
    const BoundaryView bv = sim.boundaryView();
    std::vector<Vec4> x(bv.n);
    std::vector<int> id(bv.n);
    if (bv.n) {
        memory::copyToHost(sim.backend(), x.data(), bv.x, bv.n * sizeof(Vec4));
        memory::copyToHost(sim.backend(), id.data(), bv.boundaryId, bv.n * sizeof(int));
    }
    // The simulation's own surfaces (a mesh's exact distance, a moved box where it is now), one
    // per boundary id; rebuilding them from the scene gave a mesh its bounding box's normals.
    const std::vector<Surface> surfaces = sim.hostSurfaces();
    const float h = 0.25f * sim.derived().boundarySpacing;
    std::vector<Vec3> n(bv.n);
    for (int i = 0; i < bv.n; ++i) {
        const Surface& s = surfaces.at(id[i]);
        const Vec3 p = xyz(x[i]);
        Vec3 g;
        for (int a = 0; a < 3; ++a) {
            Vec3 e;
            (a == 0 ? e.x : a == 1 ? e.y : e.z) = h;
            (a == 0 ? g.x : a == 1 ? g.y : g.z) = s.signedDistance(p + e) - s.signedDistance(p - e);
        }
        const float len = length(g);
        n[i] = len > 0 ? g / len : Vec3{};
    }
    return {std::move(x), std::move(n), std::move(id), 0.5f * sim.derived().boundarySpacing};
}

std::vector<BoundaryTriangles> boundaryWalls(const SceneDesc& scene) {
    std::vector<BoundaryTriangles> walls;
    for (size_t b = 0; b < scene.boundaries.size(); ++b) walls.push_back(boundaryTriangles(scene, int(b)));
    return walls;
}

std::vector<RigidMotion> boundaryPoses(const Simulation& sim) {
    std::vector<RigidMotion> poses;
    for (const Surface& s : sim.hostSurfaces()) poses.push_back(s.motion);  // one per boundary
    return poses;
}

void uploadBoundary(render::Renderer& r, Simulation& sim) {
    const BoundarySamples b = boundarySamples(sim);
    r.setBoundary(b.x, b.normal, b.boundaryId, b.radius);
    r.setWalls(boundaryWalls(sim.scene()));
    r.setWallPoses(boundaryPoses(sim));
    r.setParticleBounds(sim.derived().domain.min, sim.derived().domain.max);  // point sprites
}

void updateBoundary(render::Renderer& r, Simulation& sim, const render::FrameStyle& style) {
    if (!sim.boundariesMove()) return;
    r.setWallPoses(boundaryPoses(sim));
    const size_t n = sim.scene().boundaries.size();
    bool samples = style.boundaries.size() < n;  // the rest are drawn as samples
    for (const render::BoundaryLook& l : style.boundaries)
        samples = samples || l.draw == BoundaryDraw::Samples || l.draw == BoundaryDraw::Auto;
    if (samples) {
        const BoundarySamples b = boundarySamples(sim);
        r.setBoundary(b.x, b.normal, b.boundaryId, b.radius);
    }
}

void applySceneLook(render::FrameStyle& style, const SceneDesc& scene, const RenderDesc& look) {
    style.boundaries.clear();
    for (const BoundaryDesc& b : scene.boundaries) {
        render::BoundaryLook l;
        l.draw = drawStyleOf(look, b);
        l.color = b.color.value_or(look.wallColor);
        l.ownColor = b.color.has_value();
        style.boundaries.push_back(l);
    }
    style.background = look.background;
    style.lightDirection = look.lightDirection;
    style.glassOpacity = look.glassOpacity;
    style.waterColor = look.waterColor;
    style.absorption = look.absorption;
    style.surfaceField = look.surfaceField;
    style.environment = look.environment;
    style.sprayBelow = look.spray;
    style.pointSprites = look.pointSprites;
    style.computeSplats = look.computeSplats;
}

// Fixed over the animation (colours compare between frames), from the scene: hydrostatic scales.
Range defaultRange(ColorField f, const Simulation& sim) {
    const float g = length(sim.scene().fluid.gravity), H = sim.derived().referenceHeight;
    const float rho0 = sim.scene().fluid.restDensity;
    switch (f) {
        case ColorField::Velocity: return {0.f, std::sqrt(2.f * g * H)};  // free fall from H
        case ColorField::Pressure: return {0.f, rho0 * g * H};             // hydrostatic at the floor
        case ColorField::Density: return {0.98f * rho0, 1.02f * rho0};
        case ColorField::DensityError: return {-0.02f, 0.02f};
        case ColorField::Boundary: return {0.f, 1.f};
    }
    return {0.f, 1.f};
}

}  // namespace orilla::app
