// orilla: parse the subcommand, hand over, turn errors into messages and exit codes.
#include <cstdio>
#include <cstring>
#include <string>

#include "app/bench.h"
#include "app/cli.h"
#include "app/mesh_info.h"
#include "app/runner.h"
#include "sim/core/error.h"

namespace {

const char* kUsage =
    "usage: orilla <command> [options]\n"
    "\n"
    "commands:\n"
    "  run SCENE     simulate a scene: metrics.csv, probes/*.csv, params.json, snapshots/\n"
    "      --steps N | --time T   total steps or simulated seconds (default: the scene's duration)\n"
    "      --backend cpu|cuda|auto (default auto)\n"
    "      --out DIR               output folder (default out/<scene name>)\n"
    "      --set key=value         override a scene parameter (repeatable), e.g. solver.eta=0.005\n"
    "      --resume DIR            continue from the latest snapshot in DIR/snapshots\n"
    "      --quiet                 no progress line\n"
    "      --no-cache              recompute mesh samples (no read or write of ~/.cache/orilla)\n"
    "  bench         time the dam break per pass\n"
    "      --particles 10000,100000  --support 2,2.4  --steps 20  --warmup 5\n"
    "      --iterations 3 | --eta 0.01   --cell-size auto|support|half_support|double_support   --prune   --backend ...\n"
    "      --json FILE\n"
    "  mesh-info FILE  import a mesh (any assimp format), check it, sample it, report coverage\n"
    "      --spacing S   --write-samples OUT.ply (samples in the mesh's coordinates)   --no-cache\n"
    "\n"
    "exit codes: 0 success, 1 bad input or error, 2 usage, 3 the simulation diverged\n";

int runMain(int argc, char** argv) {
    orilla::app::Args args(argc, argv, 2);
    orilla::app::RunOptions options;
    while (!args.done()) {
        if (orilla::app::parseRunOption(args, options)) continue;
        const std::string a = args.next();
        if (!a.empty() && a[0] == '-') throw orilla::Error("orilla run: unknown option '" + a + "'");
        if (!options.scenePath.empty()) throw orilla::Error("orilla run: one scene at a time");
        options.scenePath = a;
    }
    if (options.scenePath.empty()) throw orilla::Error("orilla run: missing SCENE");
    return orilla::app::runCommand(options);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        std::fputs(kUsage, argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const std::string command = argv[1];
    try {
        if (command == "run") return runMain(argc, argv);
        if (command == "bench") return orilla::app::benchCommand(argc, argv);
        if (command == "mesh-info") return orilla::app::meshInfoCommand(argc, argv);
        std::fprintf(stderr, "orilla: unknown command '%s'\n\n%s", command.c_str(), kUsage);
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "orilla %s: %s\n", command.c_str(), e.what());
        return 1;
    }
}
