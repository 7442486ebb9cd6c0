// The statistics of a step's end state (metrics.csv): density errors, energy, CFL number, and how
// the fluid sits against the surfaces; the totals the divergence check needs.
#pragma once

#include "sim/boundary/surface.h"
#include "sim/scene.h"
#include "sim/solver/pass_context.h"

namespace orilla {

struct StepStats;

struct EndStateParams {
    float particleRadius = 0;  // R_f: overlapping = phi < R_f, the first layer's width and unit
    float nearWall = 0;        // the near-wall zone of the density-error split
    SurfaceList surfaces;
    Box domain;         // outside it a particle is lost
    bool flat = false;  // 2-D: y is not checked
};

struct EndStateTotals {
    int n = 0;
    long long nonFinite = 0, lost = 0, pairs = 0;
    float speedMax = 0;
};

// The bytes of backend memory measureEndState's reductions write their values into.
constexpr size_t kEndStateScratchBytes = 256;

// Fills the measured fields of stats (not step, time, dt, iterations, rejections or the model's
// metrics). phi: n floats of scratch; scratch: kEndStateScratchBytes of the backend's memory.
// One read-back (on CUDA: one wait for the device) a step.
EndStateTotals measureEndState(const PassContext& ctx, const EndStateParams& params, float* phi,
                               void* scratch, StepStats& stats);

}  // namespace orilla
