// Shared helpers of the test suite: paths, running a scene, running the orilla binary.
#pragma once

#include <sys/types.h>

#include <ostream>
#include <string>
#include <vector>

#include "sim/scene.h"

namespace orilla {

// GoogleTest prints a choice enum by its name (EnumNames, scene.h), in failures and test names.
template <class E, class = decltype(EnumNames<E>::list)>
std::ostream& operator<<(std::ostream& os, E e) {
    return os << enumName(e);
}

}  // namespace orilla

namespace orilla::test {

std::string sourcePath(const std::string& relative);  // under the repository root
std::string presetPath(const std::string& name);      // assets/scenes/<name>.json
SceneDesc loadPreset(const std::string& name, const std::vector<std::string>& overrides = {});
std::string tempDir(const std::string& name);          // a fresh, empty folder of this process
std::string readText(const std::string& path);
// Scene overrides from an environment variable, space-separated key=value (none when unset): the
// measurement tools' ORILLA_*_SET.
std::vector<std::string> overridesFromEnv(const char* name);
std::string orillaBinary();  // the orilla under test ($ORILLA_BINARY or the build's)
// Runs `orilla ARGS` (with optional environment assignments before it); returns the exit code,
// stdout+stderr in `output`.
int runOrilla(const std::string& args, std::string* output = nullptr, const std::string& env = "");
// Starts `orilla ARGS` in the background (exec'd, so that signals reach it), its stdout and stderr
// into the file `log`; its pid (negative if fork failed).
pid_t startOrilla(const std::string& args, const std::string& log);
// Waits until `path` exists, at most 120 s; whether it does.
bool waitForFile(const std::string& path);
// Starts `orilla ARGS`, waits until `readyFile` exists (at most 120 s), sends it SIGINT and
// returns its exit code (-1 if it never got ready or did not exit normally), its output in `output`.
int interruptOrilla(const std::string& args, const std::string& readyFile, std::string* output = nullptr);
// The same with orilla's stdout and stderr in a pipe whose reading end is closed just before the
// signal (Ctrl-C on `orilla ... | tee log` ends tee too): its output is lost.
int interruptOrillaAfterClosingItsOutput(const std::string& args, const std::string& readyFile);
// A box fluid block with an initial velocity (no mesh).
FluidBlock boxBlock(const Box& box, Vec3 velocity = Vec3{});
// A box boundary with the given wall faces ("-z", ...); orientation inside (a container) or outside.
BoundaryDesc boxWall(const std::string& name, Box box, std::vector<std::string> faces,
                     Orientation orientation = Orientation::Inside);

}  // namespace orilla::test
