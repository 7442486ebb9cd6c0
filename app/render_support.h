// What the commands that draw a simulation (`orilla render`, `orilla compare`) share: the
// boundary samples handed to the renderer and the default colour range of a field.
#pragma once

#include <vector>

#include "render/particle_pack.h"
#include "render/renderer.h"
#include "sim/simulation.h"

namespace orilla::app {

// The boundary samples with their fluid-side normals (for the renderer's wall culling).
struct BoundarySamples {
    std::vector<Vec4> x;
    std::vector<Vec3> normal;
    float radius = 0;
};
BoundarySamples boundarySamples(Simulation& sim);  // no GL: any thread that owns `sim`
void uploadBoundary(render::Renderer& r, Simulation& sim);

struct Range {
    float lo, hi;
};
// Fixed over an animation (colours compare between frames and runs): the scene's hydrostatic
// scales.
Range defaultRange(ColorField f, const Simulation& sim);

}  // namespace orilla::app
