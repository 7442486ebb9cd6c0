// A particle's walk shared out among `count` lanes: the boundary models' wall kernels
// (parallelForSelected with lanes, select.h; search.wall_lanes). They run over the few
// particles near a wall (8 % of the 1M dam break), and with one CUDA thread each they filled a
// fifth of the card (19 % occupancy) while each thread's walk over the images' cells or the
// boundary samples was long.
//
// The sums are the same on both backends, bit for bit: candidate k of every cell range [b, e)
// (k = j - b) goes to lane k mod count, each lane sums its candidates in the walk's order, and
// the lanes' sums are added by a butterfly (at step o, lane a < o takes lane a + o's sum:
// o = count/2, ..., 1). On CUDA each lane is a thread of one warp, visiting j = b + lane,
// b + lane + count, ..., and the butterfly is a shuffle at each step (IEEE addition commutes,
// so every lane ends with lane 0's bits). The CPU visits every candidate once, adds it into its
// lane's slot (LaneSum) and runs the butterfly over the slots. With count 1 both are the serial
// sum.
#pragma once

#include "sim/core/platform.h"
#include "sim/core/vec.h"

namespace orilla {

constexpr int kMaxLanes = 32;  // a warp

// On CUDA a group's Lanes come from lanesOfThread (its mask); the CPU reads lane and count only.
struct Lanes {
    int lane = 0, count = 1;  // count: a power of two up to kMaxLanes
    unsigned mask = 1u;       // CUDA: the group's lanes in the warp
    // The particle's position in the list the pass runs over (parallelForSelected: in the
    // selection, or its index without one), the row of what a wall kernel records of its walk
    // (GhostListView); -1: none (a CUDA selection past its room, run by its bits).
    int row = -1;
    SPH_HOST_DEVICE bool leader() const { return lane == 0; }
    // The candidates of a range [begin, end) this thread visits: first(begin), then every step().
    SPH_HOST_DEVICE int first(int begin) const { return SPH_IS_GPU_CODE ? begin + lane : begin; }
    SPH_HOST_DEVICE int step() const { return SPH_IS_GPU_CODE ? count : 1; }
    // The slot of LaneSum that candidate j of the range from `begin` adds into (the thread's own
    // sum on CUDA, its lane's on the CPU).
    SPH_HOST_DEVICE int slot(int j, int begin) const {
        return SPH_IS_GPU_CODE ? 0 : (j - begin) & (count - 1);
    }
};

// A sum over a walk shared by lanes: at(slot) += each term, total() the lanes' butterfly.
template <class T>
struct LaneSum {
    Lanes lanes;
#if SPH_IS_GPU_CODE
    T value{};
    SPH_HOST_DEVICE explicit LaneSum(const Lanes& l) : lanes(l) {}
    SPH_HOST_DEVICE T& at(int) { return value; }
    SPH_HOST_DEVICE T total() const {
        T v = value;
        for (int o = lanes.count >> 1; o > 0; o >>= 1) v = v + shuffled(v, o);
        return v;
    }

private:
    SPH_HOST_DEVICE float shuffled(float v, int o) const { return __shfl_xor_sync(lanes.mask, v, o); }
    SPH_HOST_DEVICE Vec3 shuffled(Vec3 v, int o) const {
        return Vec3{shuffled(v.x, o), shuffled(v.y, o), shuffled(v.z, o)};
    }
#else
    T slots[kMaxLanes];
    explicit LaneSum(const Lanes& l) : lanes(l) {
        for (int a = 0; a < lanes.count; ++a) slots[a] = T{};
    }
    T& at(int slot) { return slots[slot]; }
    T total() {
        for (int o = lanes.count >> 1; o > 0; o >>= 1)
            for (int a = 0; a < o; ++a) slots[a] = slots[a] + slots[a + o];
        return slots[0];
    }
#endif
};

// The group of `count` lanes that thread t of its block belongs to (count divides the warp).
SPH_HOST_DEVICE inline Lanes lanesOfThread(int t, int count) {
    const int inWarp = t & 31;
    const unsigned ones = count >= 32 ? 0xffffffffu : (1u << count) - 1u;
    return Lanes{inWarp & (count - 1), count, ones << (inWarp & ~(count - 1))};
}

}  // namespace orilla
