// One kernel source for two compilers: these macros make a function callable from CUDA kernels
// when nvcc compiles the file and leave it a plain inline host function otherwise.
#pragma once

#include <bit>
#include <cstdint>

#if defined(__CUDACC__)
#define SPH_HOST_DEVICE __host__ __device__
#define SPH_LAMBDA [=] __host__ __device__
#else
#define SPH_HOST_DEVICE
#define SPH_LAMBDA [=]
#endif

#if defined(__CUDA_ARCH__)
#define SPH_IS_GPU_CODE 1
#else
#define SPH_IS_GPU_CODE 0
#endif

#define SPH_INLINE SPH_HOST_DEVICE inline

// Set bits of v: the hardware's population count where there is one (CUDA, a -march build with
// POPCNT), else the bit-parallel sum inline: the portable x86-64 baseline has no POPCNT, and
// std::popcount would call libgcc's __popcountdi2 in every row the grid walk visits.
SPH_INLINE int popcount32(uint32_t v) {
#if SPH_IS_GPU_CODE
    return __popc(v);
#elif defined(__POPCNT__) || !(defined(__x86_64__) || defined(__i386__))
    return std::popcount(v);
#else
    v = v - ((v >> 1) & 0x55555555u);
    v = (v & 0x33333333u) + ((v >> 2) & 0x33333333u);
    return static_cast<int>((((v + (v >> 4)) & 0x0f0f0f0fu) * 0x01010101u) >> 24);
#endif
}
