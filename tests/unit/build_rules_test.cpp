// The CUDA build cannot forget a file: a source that launches device work (an SPH_LAMBDA, or a
// parallelFor/reduce on a backend that is not literally Backend::Cpu) must be in the kernel
// source list of its CMakeLists.txt, or a CUDA build compiles it with the host compiler and the
// launch throws only at run time on a GPU — which CI, having none, would never see.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

// The files of `set(NAME ...)` in a CMakeLists.txt, relative to its folder.
std::set<std::string> cmakeList(const std::string& cmakeFile, const std::string& name) {
    const std::string text = test::readText(cmakeFile);
    const size_t start = text.find("set(" + name);
    EXPECT_NE(start, std::string::npos) << name << " not in " << cmakeFile;
    std::set<std::string> files;
    if (start == std::string::npos) return files;
    std::istringstream in(text.substr(start + 4 + name.size(), text.find(')', start) - start - 4 - name.size()));
    for (std::string f; in >> f;) files.insert(f);
    return files;
}

// Why a source needs nvcc, or "" when it does not.
std::string launchesDeviceWork(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.find("SPH_LAMBDA") != std::string::npos) return "uses SPH_LAMBDA";
    static const std::regex launch(R"((parallelFor|reduce)\s*\(\s*([^,]*),)");
    for (std::sregex_iterator it(text.begin(), text.end(), launch), end; it != end; ++it)
        if ((*it)[2].str() != "Backend::Cpu") return "launches " + (*it)[1].str() + " on '" + (*it)[2].str() + "'";
    return "";
}

TEST(BuildRules, EveryDeviceLaunchIsCompiledAsCuda) {
    struct Library {
        const char* folder;
        const char* list;  // its kernel sources; null: a library never compiled as CUDA
    };
    const Library libraries[] = {{"sim", "ORILLA_KERNEL_SOURCES"}, {"render", "ORILLA_RENDER_KERNEL_SOURCES"},
                                 {"app", nullptr}};
    int scanned = 0, kernels = 0;
    for (const Library& lib : libraries) {
        const std::string root = test::sourcePath(lib.folder);
        const std::set<std::string> listed =
            lib.list ? cmakeList(root + "/CMakeLists.txt", lib.list) : std::set<std::string>{};
        for (const auto& e : fs::recursive_directory_iterator(root)) {
            if (e.path().extension() != ".cpp") continue;
            ++scanned;
            const std::string rel = fs::relative(e.path(), root).string();
            const std::string why = launchesDeviceWork(e.path().string());
            if (why.empty()) continue;
            ++kernels;
            EXPECT_TRUE(listed.count(rel))
                << lib.folder << "/" << rel << " " << why << " but is not in "
                << (lib.list ? std::string(lib.list) + " of " + lib.folder + "/CMakeLists.txt"
                             : std::string("a library compiled as CUDA"));
        }
    }
    EXPECT_GT(scanned, 30);
    EXPECT_GE(kernels, 8);  // the rule sees the kernels that exist
}

}  // namespace
