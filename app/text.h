// Numbers in the commands' messages, tables and reports: one printf-style format of one number.
#pragma once

#include <cstdio>
#include <string>

namespace orilla::app {

inline std::string fmt(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), format, v);
    return buf;
}

}  // namespace orilla::app
