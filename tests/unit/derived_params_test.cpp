// The values the boundary models get from DerivedParams instead of recomputing them: R_f, and the
// integrator's position gain, which must be what the integrator's own end-position formula does
// with a velocity changed after the step.
#include <gtest/gtest.h>

#include "sim/derived_params.h"
#include "sim/solver/integration.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

SceneDesc tank(IntegratorType type) {
    SceneDesc s;
    s.dimension = 2;
    s.fluid.spacing = 0.02f;
    s.integrator.type = type;
    FluidBlock block;
    block.box = Box{{0, 0, 0}, {0.2f, 0, 0.1f}};
    s.fluidBlocks.push_back(block);
    return s;
}

TEST(DerivedParams, PositionGainIsTheIntegratorsResponseToAChangedEndVelocity) {
    for (IntegratorType type : {IntegratorType::SymplecticEuler, IntegratorType::ModakSotelino}) {
        const SceneDesc s = tank(type);
        const DerivedParams d = deriveParams(s);
        EXPECT_FLOAT_EQ(d.particleRadius, 0.5f * s.fluid.spacing);
        // A wall that changes v_{n+1} by dv changes alpha = (v_{n+1} - v_n) / dt by dv / dt (the
        // non-pressure part: a restriction is no pressure correction); the end position moves by
        // gain dt dv.
        const float dt = 1e-3f;
        const Integrator in = makeIntegrator(s, dt);
        const Vec3 x{0.1f, 0, 0.05f}, v{0.3f, 0, -0.2f}, alpha{0, 0, -9.81f}, dv{0, 0, 0.5f};
        const Vec3 moved = in.endPosition(x, v, alpha + dv / dt, Vec3{}) - in.endPosition(x, v, alpha, Vec3{});
        EXPECT_NEAR(moved.z / (dt * dv.z), d.positionGain, 1e-3f) << static_cast<int>(type);
        EXPECT_FLOAT_EQ(d.positionGain, type == IntegratorType::ModakSotelino ? 0.5f : 1.f);
    }
}

}  // namespace
