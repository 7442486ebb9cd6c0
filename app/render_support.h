// What the commands that draw a simulation (`orilla render`, `orilla compare`, the interactive
// view) share: the boundaries handed to the renderer (samples, triangles, their poses), the
// scene's look and the default colour range of a field.
#pragma once

#include <vector>

#include "render/particle_pack.h"
#include "render/renderer.h"
#include "sim/boundary/boundary_triangles.h"
#include "sim/simulation.h"

namespace orilla::app {

// The boundary samples with their fluid-side normals (for the renderer's wall culling) and
// boundary ids (which boundaries are drawn as samples).
struct BoundarySamples {
    std::vector<Vec4> x;
    std::vector<Vec3> normal;
    std::vector<int> boundaryId;
    float radius = 0;
};
BoundarySamples boundarySamples(Simulation& sim);  // no GL: any thread that owns `sim`
// Every boundary's triangles in its own frame, in boundary order (no GL).
std::vector<BoundaryTriangles> boundaryWalls(const SceneDesc& scene);
// Every boundary's rigid transform now (no GL).
std::vector<RigidMotion> boundaryPoses(const Simulation& sim);
// The samples, the triangles and their poses (once per simulation).
void uploadBoundary(render::Renderer& r, Simulation& sim);
// Per frame: the poses, and the samples again where a moving boundary is drawn as samples.
void updateBoundary(render::Renderer& r, Simulation& sim, const render::FrameStyle& style);
// The scene's look (docs/rendering.md, "Boundaries"): each boundary's style and colour, the
// background, the key light; `look` is scene.render or the interactive panel's copy of it.
void applySceneLook(render::FrameStyle& style, const SceneDesc& scene, const RenderDesc& look);

struct Range {
    float lo, hi;
};
// Fixed over an animation (colours compare between frames and runs): the scene's hydrostatic
// scales.
Range defaultRange(ColorField f, const Simulation& sim);

}  // namespace orilla::app
