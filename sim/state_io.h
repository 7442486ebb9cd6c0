// Snapshots: the simulation state in a small binary file (magic, format version, counts, then the
// arrays in internal order so that a resumed run continues bit-identically). Written atomically:
// a temporary file renamed into place, so a crash never leaves a half-written snapshot.
//
// Render snapshots (output.snapshot_precision compact | half; docs/rendering.md, "Snapshot
// precision"): format 2, only what drawing needs — the fluid's positions, velocities, density and
// pressure, and the boundaries' rigid states — no solver state (accelerations, ids, wall fields,
// the step-rejection scale). `compact` stores them as float32 (32 bytes a particle); `half` as
// IEEE half floats (binary16): positions relative to the centre of their block of 4 x 4 x 4
// spacings, in spacings, so that a coordinate is off by at most 2^-11 spacing (4.9e-4) plus the
// float32 rounding of centre + offset; velocity in m/s (relative error 2^-11), density as
// rho / rho0 - 1 and pressure over a per-file scale (max |p| / 2^14), both to 2^-11 relative.
// --resume refuses a render snapshot (resumableSnapshot, app/runner.cpp).
#pragma once

#include <string>

#include "sim/simulation.h"

namespace orilla {

// What a render snapshot needs besides the state: the precision (Compact or Half; Full writes
// the full state), the fluid spacing (the unit of the half positions), the rest density and the
// density of the state's last evaluation (Simulation::density(), in the state's order).
struct RenderSnapshotInfo {
    SnapshotPrecision precision = SnapshotPrecision::Compact;
    float spacing = 0;
    float restDensity = 1000;
    bool evaluated = false;  // a step has evaluated the density (false at step 0)
};

void writeSnapshot(const std::string& path, const SimState& state);
void writeRenderSnapshot(const std::string& path, const SimState& state, const std::vector<float>& density,
                         const RenderSnapshotInfo& info);
// Either kind; state.precision says which. A render snapshot's a is zero and its id the file's
// order; rho is empty where the file's density was never evaluated (step 0).
SimState readSnapshot(const std::string& path);
// The precision of the snapshot at path from its header alone (throws Error like readSnapshot).
SnapshotPrecision snapshotPrecision(const std::string& path);

// IEEE 754 binary16 conversions, round to nearest even (host only: the file codec).
uint16_t floatToHalf(float f);
float halfToFloat(uint16_t h);

}  // namespace orilla
