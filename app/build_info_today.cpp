#include <ctime>

#include "app/build_info.h"

namespace orilla::app {

std::string today() {
    const std::time_t now = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof(buf), "%Y-%m-%d", std::gmtime(&now));
    return buf;
}

}  // namespace orilla::app
