// The benchmark scene is the 3-D dam break (a column a x a x 2a in a 4a x a x 2.5a tank) with
// PCISPH at a fixed dt, neighbour search every step and, by default, exactly 3 pressure
// iterations per step (min = max = 3: the same work per step as the published anchors; pass
// --eta to converge to eta instead). Each configuration runs warm-up steps, then timed steps
// twice: once plain (total wall time) and once with a device synchronisation per pass (split).
#include "app/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "app/build_info.h"
#include "app/cli.h"
#include "sim/core/error.h"
#include "sim/core/memory.h"
#include "sim/derived_params.h"
#include "sim/params.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"

namespace orilla::app {

namespace {

SceneDesc damBreak(double particles, float supportFactor, int iterations, float eta,
                   BoundaryMethod method, const SearchParams& search) {
    SceneDesc s;
    s.search = search;
    s.name = "bench_dam_break";
    s.sourcePath = "bench";
    s.dimension = 3;
    // With Akinci walls the fill leaves out the layer against each wall the column touches (x = 0,
    // y = 0, y = a, z = 0: see Simulation's fill clearance): pick the column edge na (in spacings)
    // whose remaining (na - 1)(na - 2)(2 na - 1) particles first reach the requested count.
    int na = 3;
    while (double(na - 1) * (na - 2) * (2 * na - 1) < particles) ++na;
    const float sp = 0.01f, a = na * sp;
    s.fluid.spacing = sp;
    s.fluid.supportFactor = supportFactor;
    FluidBlock col;
    col.box = Box{{0, 0, 0}, {a, a, 2 * a}};
    s.fluidBlocks.push_back(col);
    BoundaryDesc tank;
    tank.name = "tank";
    tank.box = Box{{0, 0, 0}, {4 * a, a, 2.5f * a}};
    s.boundaries.push_back(tank);
    s.boundary.method = method;
    s.solver.type = SolverType::Pcisph;
    if (iterations > 0) {
        s.solver.minIterations = s.solver.maxIterations = iterations;
    }
    s.solver.eta = eta;
    s.time.step = TimeStep::Fixed;
    // The PCISPH CFL step for the column's own height (the speed it reaches falling), fixed for
    // the whole benchmark.
    const DerivedParams d = deriveParams(s);
    s.time.dt = 0.4f * d.smoothingLength / std::sqrt(2.f * 9.81f * d.referenceHeight);
    return s;
}

struct Result {
    int fluid = 0, boundary = 0;
    float support = 0;
    double msStep = 0, particleStepsPerS = 0, neighbours = 0, interactionsPerS = 0, iterations = 0;
    double bytesPerParticle = 0, wallPerSimSecond = 0;
    std::vector<std::pair<std::string, double>> passMs;
    // Bytes per fluid particle by holder (Simulation::memoryBreakdown) and the rest of the peak:
    // arrays the model allocates at its first step, and the step's temporaries.
    std::vector<std::pair<std::string, double>> memory;
    int listCapacity = 0, listOverflow = 0;
    int ghostSlots = 0, ghostOverflow = 0;  // the ghost list's room per lane, lanes beyond it
    int wallParticles = 0;  // the last solve's particles with wall terms
    int wallLanes = 1;      // the lanes sharing each one's walk (search.wall_lanes as resolved)
};

// "name value, name value, ..." with each value in `format`.
std::string joined(const std::vector<std::pair<std::string, double>>& items, const char* format) {
    std::string out;
    for (const auto& [name, value] : items) {
        char number[32];
        std::snprintf(number, sizeof(number), format, value);
        out += (out.empty() ? "" : ", ") + name + " " + number;
    }
    return out;
}

}  // namespace

int benchCommand(int argc, char** argv) {
    Args args(argc, argv, 2);
    std::string backendName = "auto", jsonPath;
    BoundaryMethod method = BoundaryMethod::Akinci2012;
    std::vector<double> sizes{1e4, 1e5}, supports{2.0, 2.4};
    long steps = 20, warmup = 5;
    int iterations = 3;
    float eta = 0.01f;
    SearchParams search;
    std::vector<std::string> overrides;
    while (!args.done()) {
        const std::string a = args.next();
        if (a == "--backend") backendName = args.value(a);
        else if (a == "--particles") sizes = parseList(a, args.value(a));
        else if (a == "--support") supports = parseList(a, args.value(a));
        else if (a == "--steps") steps = args.integer(a, 1);
        else if (a == "--warmup") warmup = args.integer(a, 0);
        else if (a == "--iterations") iterations = static_cast<int>(args.integer(a, 1));
        else if (a == "--eta") {
            eta = static_cast<float>(args.number(a, 0));
            iterations = 0;
        } else if (a == "--method" || a == "--cell-size") {
            // Read by the scene's own parameter table (its choices and its message).
            SceneDesc checked;
            checked.boundary.method = method;
            checked.search = search;
            const char* key = a == "--method" ? "boundary.method" : "search.cell_size";
            sceneParamTable().find(key)->assign(&checked, Json(args.value(a)), a);
            method = checked.boundary.method;
            search = checked.search;
        }
        else if (a == "--prune") search.prune = true;
        else if (a == "--json") jsonPath = args.value(a);
        else if (a == "--set")
            overrides.push_back(args.value(a));
        else throw UsageError("unknown option '" + a + "'");
    }
    const Backend backend = parseBackend(backendName);
    std::printf("# orilla bench: dam break, PCISPH %s, fixed dt, %s boundary, %ld steps after %ld "
                "warm-up, search: %s cells%s\n# device: %s\n",
                iterations > 0 ? (std::to_string(iterations) + " iterations/step").c_str()
                               : ("eta " + std::to_string(eta)).c_str(),
                enumName(method), steps, warmup, enumName(search.cellSize), search.prune ? ", pruned" : "",
                deviceDescription(backend).c_str());
    std::printf("| fluid particles | support [s] | ms/step | particle-steps/s | neighbours | "
                "interactions/s | iterations | bytes/particle | wall s per sim s | split (ms/step) |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<Result> results;
    for (double n : sizes)
        for (double sf : supports) {
            memory::resetPeak(backend);
            SceneDesc scene = damBreak(n, static_cast<float>(sf), iterations, eta, method, search);
            if (!overrides.empty()) {  // --set: the scene's own parameter table, as in `run`
                Json doc = sceneToJson(scene);
                for (const std::string& o : overrides) applyOverride(doc, o);
                scene = parseScene(doc, "bench --set");
            }
            Simulation sim(scene, backend);
            for (long i = 0; i < warmup; ++i) sim.step();
            memory::synchronize(backend);
            double iters = 0, pairs = 0;
            const double t0 = wallSeconds();
            for (long i = 0; i < steps; ++i) {
                sim.step();
                iters += sim.stats().iterations;
                pairs += double(sim.lastPairCount());
            }
            memory::synchronize(backend);
            const double wall = wallSeconds() - t0;
            sim.setProfiling(true);
            for (long i = 0; i < steps; ++i) sim.step();
            Result r;
            r.fluid = sim.fluidCount();
            r.boundary = sim.boundaryCount();
            r.support = static_cast<float>(sf);
            r.msStep = 1e3 * wall / steps;
            r.particleStepsPerS = r.fluid * steps / wall;
            r.iterations = iters / steps;
            r.neighbours = pairs / steps / r.fluid;
            // Fluid-fluid pairs x neighbour passes (density, non-pressure, 2 per iteration).
            r.interactionsPerS = pairs / steps * (2 + 2 * r.iterations) * steps / wall;
            r.bytesPerParticle = double(memory::peakBytes(backend)) / r.fluid;
            size_t held = 0;
            for (const auto& [name, bytes] : sim.memoryBreakdown()) {
                r.memory.emplace_back(name, double(bytes) / r.fluid);
                held += bytes;
            }
            r.memory.emplace_back("other", double(memory::peakBytes(backend) - held) / r.fluid);
            r.listCapacity = sim.neighbourListCapacity();
            r.listOverflow = sim.neighbourListOverflow();
            r.ghostSlots = sim.ghostListSlots();
            r.ghostOverflow = sim.ghostListOverflow();
            r.wallParticles = sim.wallParticleCount();
            r.wallLanes = sim.wallLanes();
            r.wallPerSimSecond = wall / (steps * scene.time.dt);
            for (const auto& [name, ms] : sim.passTimes()) r.passMs.emplace_back(name, ms / steps);
            const std::string split = joined(r.passMs, "%.2f");
            std::printf("| %d | %.1f | %.2f | %.2e | %.1f | %.2e | %.1f | %.0f | %.3g | %s |\n",
                        r.fluid, r.support, r.msStep, r.particleStepsPerS, r.neighbours,
                        r.interactionsPerS, r.iterations, r.bytesPerParticle, r.wallPerSimSecond,
                        split.c_str());
            const std::string mem = joined(r.memory, "%.1f");
            std::printf(
                "#   bytes/particle by array: %s; neighbour list: %d slots, %d particles beyond them; "
                "wall terms: %d particles (%.1f %%), %d lanes each; ghost list: %d slots a lane, %d "
                "lanes beyond them\n",
                mem.c_str(), r.listCapacity, r.listOverflow, r.wallParticles,
                100.0 * r.wallParticles / r.fluid, r.wallLanes, r.ghostSlots, r.ghostOverflow);
            std::fflush(stdout);
            results.push_back(r);
        }
    if (!jsonPath.empty()) {
        Json out;
        out["date"] = today();
        out["commit"] = buildCommit();
        out["build"] = buildFlags();
        out["cpu"] = cpuModel();
        out["cpu_threads"] = cpuThreadCount();  // the CPU backend's (ORILLA_THREADS or every core)
        out["device"] = deviceDescription(backend);
        out["backend"] = orilla::backendName(backend);
        out["method"] = enumName(method);
        out["iterations_per_step"] = iterations;
        out["steps"] = steps;
        out["cell_size"] = enumName(search.cellSize);
        out["prune"] = search.prune;
        out["overrides"] = overrides;
        out["results"] = Json::array();
        for (const auto& r : results) {
            Json j = {{"fluid_particles", r.fluid},
                      {"boundary_particles", r.boundary},
                      {"support_spacings", r.support},
                      {"ms_per_step", r.msStep},
                      {"particle_steps_per_s", r.particleStepsPerS},
                      {"neighbours_per_particle", r.neighbours},
                      {"interactions_per_s", r.interactionsPerS},
                      {"pressure_iterations", r.iterations},
                      {"bytes_per_particle", r.bytesPerParticle},
                      {"wall_s_per_sim_s", r.wallPerSimSecond}};
            for (const auto& [name, ms] : r.passMs) j["pass_ms"][name] = ms;
            for (const auto& [name, b] : r.memory) j["bytes_per_particle_by_array"][name] = b;
            j["neighbour_list_slots"] = r.listCapacity;
            j["neighbour_list_overflow"] = r.listOverflow;
            j["wall_particles"] = r.wallParticles;
            j["wall_lanes"] = r.wallLanes;
            j["ghost_list_slots"] = r.ghostSlots;
            j["ghost_list_overflow"] = r.ghostOverflow;
            out["results"].push_back(j);
        }
        std::ofstream(jsonPath) << out.dump(2) << "\n";
    }
    return 0;
}

}  // namespace orilla::app
