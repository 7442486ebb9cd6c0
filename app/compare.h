// `orilla compare SCENE`: the paper's Figure 2 in numbers. Runs one scene with several boundary
// methods (the same solver, Δt rule and particles), each into a normal `orilla run` folder, in
// lockstep in one process; renders the same instants side by side (a labelled grid with the
// near-wall region magnified) into frames, a video and compare.png; and writes report.md,
// metrics.csv and plots measured against the geometric surfaces (docs/compare.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "sim/core/vec.h"

namespace orilla::app {

struct CompareOptions {
    RunOptions run;                    // scene, --time/--steps, --backend, --out, --set, --quiet
    std::vector<std::string> methods;  // METHOD or METHOD:READING
    int width = 1280, height = 720;    // the whole grid
    std::optional<int> fps;
    std::optional<std::string> color;  // default: pressure
    std::optional<float> rangeMin, rangeMax;
    std::optional<Vec3> regionCentre;  // the magnified region (default: the first container's
    float regionHalfHeight = 0;        //   floor corner at x min)
    std::vector<double> dtSweep;       // fixed steps to try, for the largest stable one
    double sweepTime = 0.25;           // simulated seconds of each sweep run
    bool video = true;
};

// The default list: the paper's method twice (our reading and the literal one) and the three it
// is compared with.
std::vector<std::string> defaultCompareMethods();

CompareOptions parseCompareOptions(int argc, char** argv);  // throws Error naming the flag
// Exit codes: 0 done (a method that diverged is a result, reported), 1 error.
int compareCommand(const CompareOptions& options);

}  // namespace orilla::app
