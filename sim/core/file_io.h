// Files written whole or not at all: a temporary file renamed into place, so that a crash or a
// Ctrl-C never leaves a half-written params.json, report or image.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace orilla {

// Writes `text` to `path` through `path`.tmp and a rename; throws Error naming the path.
void writeFileAtomic(const std::string& path, const std::string& text);
// The same for a file written as a stream (binary): `write` fills it.
void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace orilla
