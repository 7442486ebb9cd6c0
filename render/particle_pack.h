// Packs the fluid particles into the renderer's vertex layout: one Vec4 per particle, (x, y, z,
// colour scalar). One kernel source for both backends (sim/core/parallel.h): on the CUDA backend it
// writes from the simulator's device arrays straight into a mapped GL buffer (CUDA-GL interop, no
// host copy); on the CPU backend into host memory that is then uploaded. No GL here.
#pragma once

#include <string>

#include "sim/core/backend.h"
#include "sim/fluid.h"
#include "sim/scene.h"

namespace orilla::render {

// ColorField (sim/scene.h: output.color) and its names, enumName(f): "density_error".
ColorField parseColorField(const std::string& name);  // throws Error listing the names
const char* colorFieldUnit(ColorField f);             // "m/s", "Pa", ...

// input:  f.x (positions), f.v, f.p, f.rho on `backend` (any order: the arrays are cell-sorted);
//         f.wallFlags: the boundary model's per-particle flags (Perea-Cordero), or null.
// output: dst[i] = (x_i, scalar_i) for i < f.n, on `backend` (device memory, e.g. a mapped GL
//         buffer, on CUDA); relativeDensity[i] (when not null) = rho_i / rho0, the surface's
//         spray test (docs/rendering.md, "The water surface").
void packFluid(Backend backend, const FluidView& f, ColorField field, float restDensity, Vec4* dst,
               float* relativeDensity = nullptr);

// What a fluid packed elsewhere (without densities) is drawn with: never spray.
inline constexpr float kBulkDensity = 1.f;

}  // namespace orilla::render
