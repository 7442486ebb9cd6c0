// orilla: parse the subcommand, hand over, turn errors into messages and exit codes.
#include <cstdio>
#include <cstring>
#include <utility>
#include <string>

#include "app/batch.h"
#include "app/bench.h"
#include "app/build_info.h"
#include "app/cli.h"
#include "app/compare.h"
#include "app/interrupt.h"
#include "app/mesh_info.h"
#include "app/render_command.h"
#include "app/runner.h"
#include "app/serve.h"
#include "app/validate.h"
#include "app/view.h"
#include "sim/core/error.h"

namespace {

// The help of each command: its synopsis line and its options. `orilla --help` prints them all,
// `orilla COMMAND --help` its own, and a usage error its synopsis.
struct CommandHelp {
    const char* name;
    const char* text;
};
const CommandHelp kCommands[] = {
    {"run",
        "  run SCENE     simulate a scene: metrics.csv, probes/*.csv, params.json, snapshots/\n"
        "      --steps N | --time T   total steps or simulated seconds (default: the scene's duration)\n"
        "      --backend cpu|cuda|auto (default auto)\n"
        "      --out DIR               output folder (default out/<scene name>)\n"
        "      --set key=value         override a scene parameter (repeatable), e.g. solver.eta=0.005\n"
        "      --resume DIR            continue from the latest snapshot in DIR/snapshots; without\n"
        "                              SCENE with the run's own parameters (DIR/params.json)\n"
        "      --export vtu,ply        the fluid particles at output.fps into DIR/exports:\n"
        "                              particles_NNNNN.vtu (ParaView: open particles.pvd) and/or .ply\n"
        "      --export surface.ply,surface.obj  (also in the list) the fluid's surface mesh per frame:\n"
        "                              surface_NNNNN.ply (binary, normals) and/or .obj, for Blender\n"
        "      --export-boundary       with --export: the boundary samples too (boundary_NNNNN.*)\n"
        "      --quiet                 no progress line\n"
        "      --profile               time every pass of the step (the device synchronised after\n"
        "                              each): ms per step per pass in run.json (pass_ms) and printed\n"
        "      --no-cache              recompute mesh samples (no read or write of ~/.cache/orilla)\n"},
    {"render",
        "  render SCENE  simulate and render frames (PNG) and a video: the run options, plus\n"
        "      --frames N | --time T   frames from now, or up to simulated time T (default: duration)\n"
        "      --fps F  --size WxH     frame rate and size (default: the scene's output section)\n"
        "      --color FIELD           velocity|pressure|density|density_error|boundary\n"
        "      --range MIN,MAX         colour-map range (default: from the scene's hydrostatic scales)\n"
        "      --overlay               ImGui panel: time, step, particles, ms/step, density error, method\n"
        "      --video FILE.mp4        H.264 through FFmpeg's libraries (when built with them; .mp4 only)\n"
        "      --resume DIR            in the render's own folder: continue its numbering and its video\n"
        "      --overwrite             replace the frames and the video of an earlier render (else: exit 2)\n"
        "      --from RUN_DIR          render the snapshots of a run (one a frame) without simulating\n"
        "      --compare GOLDEN_DIR    compare each frame with GOLDEN_DIR/frame_*.png; exit 4 if any differs\n"
        "      --update-golden         with --compare: write the frames into GOLDEN_DIR instead\n"
        "      --tolerance C[,F]       a pixel differs when a channel differs by > C (24); fail above\n"
        "                              a fraction F of such pixels (0.005)\n"
        "      --surface               screen-space fluid surface (smoothed depth, thickness, refraction)\n"
        "      --supersample N         render at N times the size and filter down (anti-aliasing, 1..4)\n"
        "      --no-colorbar  --timing (median times of pack, interop map/unmap, impostor pass...)\n"
        "      --encode-threads N      PNG encoders off the render path (default: the cores, 0: none)\n"},
    {"view",
        "  view SCENE    the interactive panel in a window (GLFW; needs a display): play, pause, step,\n"
        "                reset, the scene's parameters live or on reset, colours, camera, plots, recording\n"
        "      --backend cpu|cuda|auto  --set key=value  --size WxH (default 1280x720)\n"
        "      --out DIR               screenshots and recordings (default out/<scene>/interactive)\n"
        "      --paused                start paused\n"
        "      --script FILE           timed input: [{\"frame\": 30, \"click\": \"Pause\"}, ...] (docs/interactive.md)\n"
        "      --frames N  --report FILE   quit after N frames; write the final state as JSON\n"},
    {"serve",
        "  serve SCENE   the same panel in a browser: renders headlessly (EGL) and serves the frames and\n"
        "                the input over HTTP; one client controls, the others watch (README, Interactive)\n"
        "      --port P (default 8080; 0: any free port)  --bind ADDR (default 127.0.0.1)\n"
        "      --fps F (default 30)  --quality Q (JPEG, default 80)\n"
        "      --backend  --set  --size  --out  --paused  --frames N  --report FILE   as for view\n"},
    {"bench",
        "  bench         time the dam break per pass\n"
        "      --particles 10000,100000  --support 2,2.4  --steps 20  --warmup 5\n"
        "      --iterations 3 | --eta 0.01   --cell-size auto|support|half_support|double_support   --prune   --backend ...\n"
        "      --method akinci2012|perea_cordero|oger2006|becker2009 (the boundary model)\n"
        "      --set key=value (any scene parameter, e.g. search.neighbour_list=off; repeatable)\n"
        "      --json FILE\n"},
    {"compare",
        "  compare SCENE  run the boundary methods side by side: a labelled picture with the near-wall\n"
        "                region magnified, a video in sync, report.md, metrics.csv and plots; the run options, plus\n"
        "      --methods LIST          default perea_cordero,perea_cordero:paper_literal,oger2006,becker2009,akinci2012\n"
        "      --size WxH  --fps F  --color FIELD (default pressure)  --range MIN,MAX\n"
        "      --region X,Y,Z,HALF     the magnified region (default: the tank's floor corner at x min)\n"
        "      --dt-sweep DT1,DT2,...  the largest stable fixed step (each run --sweep-time S, default 0.25)\n"
        "      --no-video\n"},
    {"validate",
        "  validate [CASE...]  run validation cases against experiments and exact solutions for every\n"
        "                boundary method: report.md with plots, summary.csv, the CSVs behind the plots\n"
        "      --resolution coarse|fine|all|NAME,... (default coarse)  --methods LIST (default the four methods)\n"
        "      --backend cpu|cuda|auto  --out DIR (default out/validate)  --set key=value (every run)\n"
        "      --cases DIR (default assets/scenes/validation)  --list  --quiet\n"
        "      --reuse                 evaluate finished runs of the same scene and overrides, run the rest\n"},
    {"batch",
        "  batch SWEEP.json  run a sweep (scenes x commands x --set values, docs/batch.md) as one process\n"
        "                per task: finished tasks skipped, a failed one tried again, tasks.csv and report.md\n"
        "      --gpus all|N            one worker per visible GPU (CUDA_VISIBLE_DEVICES), --backend cuda\n"
        "      --workers N             N CPU workers (--backend cpu), each with cores/N threads (default 1)\n"
        "      --out DIR               one folder per task, the index (default out/batch/<sweep name>)\n"
        "      --emit slurm|list       write DIR/slurm.sh (a job array, one task per index) and\n"
        "                              DIR/tasks.txt, or print one command per task; runs nothing\n"
        "      --task I                run task I alone (what each Slurm array index runs; no index)\n"
        "      --index                 rewrite DIR/tasks.csv and report.md from the task folders\n"
        "      --retries N             further attempts of a failed task (default 1)   --quiet\n"},
    {"mesh-info",
        "  mesh-info FILE  import a mesh (any assimp format), check it, sample it, report coverage\n"
        "      --spacing S   --write-samples OUT.ply (samples in the mesh's coordinates)   --no-cache\n"},
};

const char* kExitCodes =
    "exit codes: 0 success, 1 bad input or error, 2 usage, 3 the simulation diverged,\n"
    "            4 rendered frames differ from the golden ones, 130 interrupted (Ctrl-C, SIGTERM:\n"
    "            outputs closed, run.json says interrupted, a snapshot to --resume from)\n";

void printUsage(std::FILE* to) {
    std::fputs("usage: orilla <command> [options]\n       orilla --version\n\ncommands:\n", to);
    for (const CommandHelp& c : kCommands) std::fputs(c.text, to);
    std::fprintf(to, "\n%s", kExitCodes);
}

const CommandHelp* findCommand(const std::string& name) {
    for (const CommandHelp& c : kCommands)
        if (name == c.name) return &c;
    return nullptr;
}

// The first line of a command's help, "  run SCENE     simulate ...", as its form ("run SCENE")
// and its description.
std::pair<std::string, std::string> synopsis(const CommandHelp& c) {
    std::string line(c.text, std::strchr(c.text, '\n') - c.text);
    line = line.substr(line.find_first_not_of(' '));
    const size_t gap = line.find("  ");
    if (gap == std::string::npos) return {line, ""};
    return {line.substr(0, gap), line.substr(line.find_first_not_of(' ', gap))};
}

int runMain(int argc, char** argv) {
    orilla::app::RunOptions options;
    orilla::app::parseSceneCommand(
        argc, argv, 2, options, [](const std::string&, orilla::app::Args&) { return false; }, "params.json");
    return orilla::app::runCommand(options);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        printUsage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const std::string command = argv[1];
    if (command == "--version" || command == "version") {
        std::printf("orilla %s\n", orilla::app::buildCommit());
        return 0;
    }
    const CommandHelp* help = findCommand(command);
    if (!help) {
        std::fprintf(stderr, "orilla: unknown command '%s'\n\n", command.c_str());
        printUsage(stderr);
        return 2;
    }
    for (int i = 2; i < argc; ++i)
        if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
            // The description (the first line and the lines that continue it), then the options.
            const auto [form, what] = synopsis(*help);
            std::string rest = std::strchr(help->text, '\n') + 1, description = what;
            while (!rest.empty() && rest.find("      --") != 0) {
                const size_t end = rest.find('\n');
                const std::string line = rest.substr(0, end);
                description += " " + line.substr(line.find_first_not_of(' '));
                rest = end == std::string::npos ? "" : rest.substr(end + 1);
            }
            std::printf("usage: orilla %s [options]\n  %s\n\noptions:\n%s\n%s", form.c_str(), description.c_str(),
                        rest.c_str(), kExitCodes);
            return 0;
        }
    orilla::app::installInterruptHandler();
    try {
        if (command == "run") return runMain(argc, argv);
        if (command == "render")
            return orilla::app::renderCommand(orilla::app::parseRenderOptions(argc, argv));
        if (command == "view") return orilla::app::viewCommand(argc, argv);
        if (command == "serve") return orilla::app::serveCommand(argc, argv);
        if (command == "bench") return orilla::app::benchCommand(argc, argv);
        if (command == "compare")
            return orilla::app::compareCommand(orilla::app::parseCompareOptions(argc, argv));
        if (command == "validate")
            return orilla::app::validateCommand(orilla::app::parseValidateOptions(argc, argv));
        if (command == "batch") return orilla::app::batchCommand(orilla::app::parseBatchOptions(argc, argv));
        return orilla::app::meshInfoCommand(argc, argv);  // the last of kCommands
    } catch (const orilla::app::UsageError& e) {
        std::fprintf(stderr, "orilla %s: %s\nusage: orilla %s [options]   (orilla %s --help: the options)\n",
                     command.c_str(), e.what(), synopsis(*help).first.c_str(), command.c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "orilla %s: %s\n", command.c_str(), e.what());
        return 1;
    }
}
