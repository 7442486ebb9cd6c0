// One kernel source for two compilers: these macros make a function callable from CUDA kernels
// when nvcc compiles the file and leave it a plain inline host function otherwise.
#pragma once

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
