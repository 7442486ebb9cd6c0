// Snapshots: the simulation state in a small binary file (magic, format version, counts, then the
// arrays in internal order so that a resumed run continues bit-identically). Written atomically:
// a temporary file renamed into place, so a crash never leaves a half-written snapshot.
#pragma once

#include <string>

#include "sim/simulation.h"

namespace orilla {

void writeSnapshot(const std::string& path, const SimState& state);
SimState readSnapshot(const std::string& path);

}  // namespace orilla
