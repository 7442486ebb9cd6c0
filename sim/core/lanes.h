// Several threads of one warp sharing one particle's walk: the wall kernels on CUDA
// (parallelForSelected with lanes > 1, select.h). They run over the few particles near a wall
// (8 % of the 1M dam break), one thread each filled a fifth of the card (19 % occupancy), and
// each thread's walk over the images' cells or the boundary samples is long: with `count` lanes
// per particle lane l takes the candidates l, l + count, ... of every cell range and sum() adds the
// lanes' partial sums.
//
// The sum is a butterfly of shuffles: at each step lane a adds lane a^o's value, and IEEE
// addition commutes, so every lane ends with the same bits, the same run to run. On the CPU
// count is 1: the walk and the sum are the serial ones, bit for bit (CPU results do not depend on
// the lanes; CUDA's differ from them by the summation order, within the parity tolerance).
#pragma once

#include "sim/core/platform.h"
#include "sim/core/vec.h"

namespace orilla {

struct Lanes {
    int lane = 0, count = 1;  // count: a power of two up to 32
    unsigned mask = 1u;       // CUDA: the group's lanes in the warp
    SPH_HOST_DEVICE bool leader() const { return lane == 0; }
    // The first candidate of a range [begin, end) this lane takes; then every count-th.
    SPH_HOST_DEVICE int first(int begin) const { return begin + lane; }
    SPH_HOST_DEVICE float sum(float v) const {
#if SPH_IS_GPU_CODE
        for (int o = count >> 1; o > 0; o >>= 1) v += __shfl_xor_sync(mask, v, o);
#endif
        return v;
    }
    SPH_HOST_DEVICE Vec3 sum(Vec3 v) const { return Vec3{sum(v.x), sum(v.y), sum(v.z)}; }
};

// The group of `count` lanes that thread t of its block belongs to (count divides the warp).
SPH_HOST_DEVICE inline Lanes lanesOfThread(int t, int count) {
    const int inWarp = t & 31;
    const unsigned ones = count >= 32 ? 0xffffffffu : (1u << count) - 1u;
    return Lanes{inWarp & (count - 1), count, ones << (inWarp & ~(count - 1))};
}

}  // namespace orilla
