#include "sim/derived_params.h"

#include <algorithm>
#include <cmath>

#include "sim/core/error.h"
#include "sim/kernel.h"
#include "sim/solver/integration.h"
#include "sim/solver/pcisph.h"

namespace orilla {

namespace {
float fluidColumnHeight(const SceneDesc& s) {
    float lo = kHuge, hi = -kHuge;
    for (const auto& b : s.fluidBlocks) {
        lo = std::min(lo, b.box.min.z);
        hi = std::max(hi, b.box.max.z);
    }
    return hi - lo;
}

Box sceneBounds(const SceneDesc& s, float margin) {
    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (const auto& b : s.fluidBlocks) lo = vmin(lo, b.box.min), hi = vmax(hi, b.box.max);
    for (const auto& b : s.boundaries) lo = vmin(lo, b.box.min), hi = vmax(hi, b.box.max);
    const Vec3 m{margin, margin, margin};
    return Box{lo - m, hi + m};
}

}  // namespace

DerivedParams deriveParams(const SceneDesc& s) {
    DerivedParams d;
    const float sp = s.fluid.spacing;
    d.particleRadius = 0.5f * sp;
    d.mass = s.fluid.restDensity * (s.dimension == 3 ? sp * sp * sp : sp * sp);
    d.supportRadius = s.fluid.supportFactor * sp;
    d.smoothingLength = 0.5f * d.supportRadius;
    d.referenceHeight = s.fluid.referenceHeight > 0 ? s.fluid.referenceHeight : fluidColumnHeight(s);
    const float g = length(s.fluid.gravity);
    d.soundSpeed = s.solver.soundSpeed > 0 ? s.solver.soundSpeed
                                           : 10.f * std::sqrt(2.f * g * d.referenceHeight);
    if (!(d.soundSpeed > 0))
        throw Error(s.sourcePath + ": /solver/sound_speed: c0 = 10 sqrt(2 g H) is 0 (no gravity); "
                                   "set solver.sound_speed");
    d.boundarySpacing = s.boundary.spacing * d.particleRadius;
    d.domain = s.domain ? *s.domain : sceneBounds(s, d.supportRadius);
    if (s.dimension == 2) d.domain.min.y = d.domain.max.y = 0;
    const CubicSpline k = CubicSpline::make(d.supportRadius, s.dimension);
    d.pcisphDeltaFactor = pcisphDeltaFactor(k, sp, s.dimension, d.mass, s.fluid.restDensity);
    d.positionGain = makeIntegrator(s, 0.f).restrictedVelocityGain();
    return d;
}

}  // namespace orilla
