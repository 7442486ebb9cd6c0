// The interactive hand (assets/scenes/hand.json, docs/interactive.md): a paddle whose velocity is
// set between steps, as the panel sets it from the cursor, dragged through the pool at the
// panel's maximum speed (kHandMaxSpeed) forth and back. With the paper's method, Akinci 2012 and
// Becker 2009 no fluid particle ends a step behind a surface, and the fluid is pushed (it moves
// at a good part of the hand's speed). Oger 2006 is left out: its ghosts, mirrored across the
// planes of a paddle 3.3 spacings thick, let particles through even with the paddle at rest
// (2 at rest, 9 at 0.5 m/s, 13 at 1 m/s: docs/interactive.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "app/interactive.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

TEST(Hand, DraggedAtTheMaximumSpeedNoParticlePenetrates) {
    for (const char* method : {"akinci2012", "perea_cordero", "becker2009"}) {
        // 2-D (the x-z plane of the preset): the same pool and paddle, fast enough for CI.
        const SceneDesc scene =
            test::loadPreset("hand", {"dimension=2", std::string("boundary.method=") + method});
        int hand = -1;
        for (size_t b = 0; b < scene.boundaries.size(); ++b)
            if (scene.boundaries[b].name == "hand") hand = int(b);
        ASSERT_GE(hand, 0);
        Simulation sim(scene, Backend::Cpu);
        long worst = 0, lost = 0;
        double fastest = 0;
        // Forth then back, 0.2 m each way (the paddle stays clear of the tank's walls).
        for (const float direction : {1.f, -1.f}) {
            sim.setBoundaryVelocity(hand, Vec3{direction * app::kHandMaxSpeed, 0.f, 0.f});
            const double end = sim.time() + 0.2 / app::kHandMaxSpeed;
            while (sim.time() < end) {
                sim.step();
                worst = std::max(worst, sim.stats().penetrating);
                lost = std::max(lost, sim.stats().lost);
                fastest = std::max(fastest, sim.stats().speedMax);
            }
        }
        std::printf("  %s: %d fluid particles, %ld steps, max penetrating %ld, fastest %.2f m/s\n", method,
                    sim.fluidCount(), sim.stepIndex(), worst, fastest);
        EXPECT_EQ(worst, 0) << method;
        EXPECT_EQ(lost, 0) << method;
        EXPECT_GT(fastest, 0.5 * app::kHandMaxSpeed) << method << ": the paddle did not push the fluid";
    }
}
