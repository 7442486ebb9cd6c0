#include "tests/support/test_support.h"

#include <array>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <csignal>
#include <sys/wait.h>
#include <unistd.h>

#include "sim/scene_loader.h"

namespace fs = std::filesystem;

namespace orilla::test {

namespace {
// The build's paths, overridable from the environment for a copied bundle (a GPU node).
std::string fromEnv(const char* name, const char* fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}
}  // namespace

std::string sourcePath(const std::string& relative) {
    return fromEnv("ORILLA_SOURCE_DIR", ORILLA_SOURCE_DIR) + "/" + relative;
}
std::string orillaBinary() { return fromEnv("ORILLA_BINARY", ORILLA_BINARY); }
std::string presetPath(const std::string& name) { return sourcePath("assets/scenes/" + name + ".json"); }

SceneDesc loadPreset(const std::string& name, const std::vector<std::string>& overrides) {
    return loadScene(presetPath(name), overrides);
}

std::string tempDir(const std::string& name) {
    // One folder per process: ctest runs tests in parallel processes, each its own.
    const fs::path p = fs::temp_directory_path() /
                       ("orilla_test_" + std::to_string(getpid()) + "_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<std::string> overridesFromEnv(const char* name) {
    std::vector<std::string> out;
    if (const char* value = std::getenv(name)) {
        std::istringstream in(value);
        for (std::string kv; in >> kv;) out.push_back(kv);
    }
    return out;
}

int runOrilla(const std::string& args, std::string* output, const std::string& env) {
    const std::string cmd =
        env + (env.empty() ? "" : " ") + fromEnv("ORILLA_BINARY", ORILLA_BINARY) + " " + args + " 2>&1";
    std::FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe) return -1;
    std::string out;
    std::array<char, 4096> buf;
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
    const int status = pclose(pipe);
    if (output) *output = out;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

pid_t startOrilla(const std::string& args, const std::string& log) {
    // `exec` so that a signal reaches orilla, not the shell.
    const std::string cmd = "exec " + orillaBinary() + " " + args + " > " + log + " 2>&1";
    const pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

bool waitForFile(const std::string& path) {
    for (int i = 0; i < 1200; ++i) {
        if (fs::exists(path)) return true;
        usleep(100000);
    }
    return false;
}

int interruptOrilla(const std::string& args, const std::string& readyFile, std::string* output) {
    static int count = 0;
    const std::string log = (fs::temp_directory_path() / ("orilla_interrupt_" + std::to_string(getpid()) + "_" +
                                                          std::to_string(++count) + ".log")).string();
    const pid_t pid = startOrilla(args, log);
    if (pid < 0) return -1;
    const bool ready = waitForFile(readyFile);
    kill(pid, ready ? SIGINT : SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    if (output) *output = readText(log);
    return ready && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int interruptOrillaAfterClosingItsOutput(const std::string& args, const std::string& readyFile) {
    int fds[2];
    if (pipe(fds) != 0) return -1;
    const std::string cmd = "exec " + fromEnv("ORILLA_BINARY", ORILLA_BINARY) + " " + args;
    const pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        close(fds[0]);
        dup2(fds[1], 1);
        dup2(fds[1], 2);
        close(fds[1]);
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    close(fds[1]);
    const bool ready = waitForFile(readyFile);
    close(fds[0]);  // the reader is gone, as `| tee` is after Ctrl-C: writes fail from now on
    kill(pid, ready ? SIGINT : SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    return ready && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

BoundaryDesc boxWall(const std::string& name, Box box, std::vector<std::string> faces,
                     Orientation orientation) {
    BoundaryDesc b;
    b.name = name;
    b.box = box;
    b.faces = std::move(faces);
    b.orientation = orientation;
    return b;
}

FluidBlock boxBlock(const Box& box, Vec3 velocity) {
    FluidBlock b;
    b.box = box;
    b.velocity = velocity;
    return b;
}

}  // namespace orilla::test
