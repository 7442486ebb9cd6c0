// Command-line parsing for the orilla subcommands: a small argument cursor with typed getters
// whose errors name the flag.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/core/error.h"

namespace orilla::app {

// A command line that does not parse (an unknown option, a missing or malformed flag value, a
// missing operand): main() prints it with the command's usage line and exits 2. Errors in what
// the flags name (a scene that does not load, a folder without snapshots) stay Error, exit 1.
class UsageError : public Error {
public:
    using Error::Error;
};

class Args {
public:
    Args(int argc, char** argv, int first);
    bool done() const { return m_pos >= m_args.size(); }
    const std::string& peek() const { return m_args[m_pos]; }
    std::string next() { return m_args[m_pos++]; }
    // The value after `flag`; throws Error when it is missing.
    std::string value(const std::string& flag);
    long integer(const std::string& flag, long min);
    double number(const std::string& flag, double minExclusive);

private:
    std::vector<std::string> m_args;
    size_t m_pos = 0;
};

// --export vtu,ply and --export-boundary: particle files per output.fps frame (app/exports.h).
struct ExportOptions {
    bool vtu = false, ply = false;
    bool surfacePly = false, surfaceObj = false;  // the fluid's surface mesh (surface.ply, surface.obj)
    bool boundary = false;  // the boundary samples too
    int fps = 0;            // frames per simulated second; 0: the scene's output.fps (render: its --fps)
    bool particles() const { return vtu || ply; }
    bool surface() const { return surfacePly || surfaceObj; }
    bool any() const { return particles() || surface(); }
};

// The options of `orilla run` (and, later, of `orilla render`, which adds its own).
struct RunOptions {
    std::string scenePath;
    std::optional<long> steps;     // total steps (overrides the scene's duration)
    std::optional<double> time;    // total simulated time
    std::string backend = "auto";
    std::string outDir;            // default: out/<scene name>
    std::vector<std::string> overrides;
    std::string resumeDir;
    bool quiet = false;
    bool profile = false;          // time every pass of the step (run.json's pass_ms)
    ExportOptions exports;
};

// Parses one run option at the cursor; false if it is not one.
bool parseRunOption(Args& args, RunOptions& o);
// The command line of a command on one scene, argv[first...]: the run options, the command's own
// flags (`own(flag, args)` reads a flag's value from args and returns false for a flag it does
// not know), and exactly one SCENE. Throws Error naming the flag. With `resumeScene` (a file
// name), --resume DIR without a SCENE takes DIR/resumeScene: `orilla run --resume DIR` continues
// with the parameters the run was produced with (its params.json).
void parseSceneCommand(int argc, char** argv, int first, RunOptions& run,
                       const std::function<bool(const std::string& flag, Args& args)>& own,
                       const char* resumeScene = nullptr);
std::vector<double> parseList(const std::string& flag, const std::string& text);
// "WxH" with minSide <= W, H <= 16384, and "MIN,MAX" with MIN < MAX; errors name the flag.
std::pair<int, int> parseSize(const std::string& flag, const std::string& text, int minSide);
std::pair<float, float> parseRange(const std::string& flag, const std::string& text);

// Seconds on a steady clock (progress lines, ETA, benchmark timing).
double wallSeconds();

}  // namespace orilla::app
