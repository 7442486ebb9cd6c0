// What the reports say about the code and the day that produced them.
#pragma once

#include <string>

namespace orilla::app {

// The git commit of the source tree at build time ("abc1234", "abc1234+changes" when tracked
// files had changes, "unknown" outside a git checkout).
const char* buildCommit();
// Today's date in UTC, YYYY-MM-DD.
std::string today();
// How the binary was built: build type, compiler and flags, CUDA and its architectures.
const char* buildFlags();
// The host CPU's model name (/proc/cpuinfo; "unknown" elsewhere).
std::string cpuModel();

}  // namespace orilla::app
