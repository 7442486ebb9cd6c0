// The density pass: rho_i = sum_j m W_ij at the evaluation state (+ the boundary model's term),
// and each particle's fluid neighbour count.
#pragma once

#include "sim/solver/pass_context.h"

namespace orilla {

// Writes f.rho and f.neighbours. Instantiated for every BoundaryTerms alternative (density.cpp).
template <class Terms>
void computeDensity(const PassContext& ctx, const Terms& terms);

}  // namespace orilla
