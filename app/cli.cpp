#include "app/cli.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "app/exports.h"
#include "sim/core/error.h"
#include "sim/mesh/mesh_cache.h"

namespace orilla::app {

double wallSeconds() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

Args::Args(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i) m_args.emplace_back(argv[i]);
}

std::string Args::value(const std::string& flag) {
    if (done()) throw UsageError(flag + ": missing value");
    return next();
}

long Args::integer(const std::string& flag, long min) {
    const std::string v = value(flag);
    char* end = nullptr;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end || x < min)
        throw UsageError(flag + ": expected an integer >= " + std::to_string(min) + ", got '" + v + "'");
    return x;
}

double Args::number(const std::string& flag, double minExclusive) {
    const std::string v = value(flag);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || !std::isfinite(x) || x <= minExclusive)
        throw UsageError(flag + ": expected a number > " + std::to_string(minExclusive) + ", got '" + v +
                    "'");
    return x;
}

bool parseRunOption(Args& args, RunOptions& o) {
    const std::string& a = args.peek();
    if (a == "--steps") {
        args.next();
        if (o.time) throw UsageError("--steps and --time exclude each other");
        o.steps = args.integer("--steps", 0);
    } else if (a == "--time") {
        args.next();
        if (o.steps) throw UsageError("--steps and --time exclude each other");
        o.time = args.number("--time", 0.0);
    } else if (a == "--backend") {
        args.next();
        o.backend = args.value("--backend");
    } else if (a == "--out") {
        args.next();
        o.outDir = args.value("--out");
    } else if (a == "--set") {
        args.next();
        o.overrides.push_back(args.value("--set"));
    } else if (a == "--resume") {
        args.next();
        o.resumeDir = args.value("--resume");
    } else if (a == "--export") {
        args.next();
        const ExportOptions formats = parseExportFormats(args.value("--export"));
        o.exports.vtu = formats.vtu;
        o.exports.ply = formats.ply;
        o.exports.surfacePly = formats.surfacePly;
        o.exports.surfaceObj = formats.surfaceObj;
    } else if (a == "--export-boundary") {
        args.next();
        o.exports.boundary = true;
    } else if (a == "--no-cache") {  // mesh samples: recompute, do not read or write the cache
        args.next();
        mesh::setCacheEnabled(false);
    } else if (a == "--quiet" || a == "-q") {
        args.next();
        o.quiet = true;
    } else if (a == "--profile") {
        args.next();
        o.profile = true;
    } else {
        return false;
    }
    return true;
}

std::vector<double> parseList(const std::string& flag, const std::string& text) {
    std::vector<double> out;
    std::stringstream s(text);
    std::string item;
    while (std::getline(s, item, ',')) {
        char* end = nullptr;
        const double x = std::strtod(item.c_str(), &end);
        if (item.empty() || *end || !(x > 0))
            throw UsageError(flag + ": expected a comma-separated list of positive numbers, got '" +
                        text + "'");
        out.push_back(x);
    }
    if (out.empty()) throw UsageError(flag + ": empty list");
    return out;
}

std::pair<int, int> parseSize(const std::string& flag, const std::string& text, int minSide) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < minSide || h < minSide ||
        w > 16384 || h > 16384)
        throw UsageError(flag + ": expected WxH with " + std::to_string(minSide) + " <= W, H <= 16384, got '" +
                    text + "'");
    return {w, h};
}

std::pair<float, float> parseRange(const std::string& flag, const std::string& text) {
    float lo = 0, hi = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%f,%f%c", &lo, &hi, &tail) != 2 || !(hi > lo))
        throw UsageError(flag + ": expected MIN,MAX with MIN < MAX, got '" + text + "'");
    return {lo, hi};
}

void parseSceneCommand(int argc, char** argv, int first, RunOptions& run,
                       const std::function<bool(const std::string& flag, Args& args)>& own,
                       const char* resumeScene) {
    Args args(argc, argv, first);
    while (!args.done()) {
        if (parseRunOption(args, run)) continue;
        const std::string a = args.next();
        if (!a.empty() && a[0] == '-') {
            // A flag's value that does not parse (e.g. --color vorticity) is a usage error too.
            try {
                if (!own(a, args)) throw UsageError("unknown option '" + a + "'");
            } catch (const UsageError&) {
                throw;
            } catch (const Error& e) {
                throw UsageError(e.what());
            }
            continue;
        }
        if (!run.scenePath.empty()) throw UsageError("one scene at a time");
        run.scenePath = a;
    }
    if (run.scenePath.empty() && resumeScene && !run.resumeDir.empty()) {
        run.scenePath = (std::filesystem::path(run.resumeDir) / resumeScene).string();
        if (!std::filesystem::exists(run.scenePath))
            throw Error("--resume " + run.resumeDir + ": no " + resumeScene +
                        " there (not a run's folder?); give the scene file too: SCENE --resume DIR");
    }
    if (run.scenePath.empty()) throw UsageError("missing SCENE");
    if (run.exports.boundary && !run.exports.particles())
        throw UsageError("--export-boundary: needs --export vtu, ply or vtu,ply");
}

}  // namespace orilla::app
