// The colour map of every field (and of the colour bar): a piecewise-linear table sampled from
// matplotlib's "viridis" (van der Walt & Smith 2015), perceptually uniform and readable in grey.
// The table lives here once; the shaders receive it as a uniform array.
#pragma once

#include <array>

#include "sim/core/vec.h"

namespace orilla::render {

constexpr int kColormapSize = 9;
constexpr std::array<Vec3, kColormapSize> kViridis = {{
    {0.267004f, 0.004874f, 0.329415f}, {0.275191f, 0.194905f, 0.496005f},
    {0.212395f, 0.359683f, 0.551710f}, {0.153364f, 0.497000f, 0.557724f},
    {0.122312f, 0.633153f, 0.530398f}, {0.288921f, 0.758394f, 0.428426f},
    {0.626579f, 0.854645f, 0.223353f}, {0.993248f, 0.906157f, 0.143936f},
    {0.993248f, 0.906157f, 0.143936f},  // repeated: f = 1 needs no special case
}};

// f in [0, 1] (clamped); the same interpolation as colormap() in shaders/common.glsl.
inline Vec3 colormap(float f) {
    f = f < 0.f ? 0.f : (f > 1.f ? 1.f : f);
    const float s = f * (kColormapSize - 2);
    int i = static_cast<int>(s);
    if (i > kColormapSize - 2) i = kColormapSize - 2;
    const float t = s - i;
    return kViridis[i] * (1.f - t) + kViridis[i + 1] * t;
}

}  // namespace orilla::render
