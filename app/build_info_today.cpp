#include <ctime>
#include <fstream>

#include "app/build_info.h"

namespace orilla::app {

std::string today() {
    const std::time_t now = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof(buf), "%Y-%m-%d", std::gmtime(&now));
    return buf;
}

const char* buildFlags() {
#ifdef ORILLA_BUILD_FLAGS
    return ORILLA_BUILD_FLAGS;
#else
    return "unknown";
#endif
}

std::string cpuModel() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0) {
            const size_t colon = line.find(':');
            if (colon != std::string::npos && colon + 2 <= line.size()) return line.substr(colon + 2);
        }
    return "unknown";
}

}  // namespace orilla::app
