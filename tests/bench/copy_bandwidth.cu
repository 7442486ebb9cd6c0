// The card's measured copy bandwidth (docs/BENCHMARKS.md: the heaviest pass's DRAM bandwidth is
// reported against it): a device-to-device cudaMemcpy and a float4 read+write kernel over 1 GiB,
// timed with CUDA events after a warm-up. Bandwidth counts bytes read plus bytes written.
#include <cstdio>
#include <cuda_runtime.h>

__global__ void copyKernel(const float4* __restrict__ in, float4* __restrict__ out, size_t n) {
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n; i += size_t(gridDim.x) * blockDim.x)
        out[i] = in[i];
}

int main() {
    const size_t bytes = size_t(1) << 30, n = bytes / sizeof(float4);
    float4 *a = nullptr, *b = nullptr;
    if (cudaMalloc(&a, bytes) != cudaSuccess || cudaMalloc(&b, bytes) != cudaSuccess) {
        std::fprintf(stderr, "copy_bandwidth: no CUDA device or not enough memory\n");
        return 1;
    }
    cudaMemset(a, 0, bytes);
    cudaEvent_t t0, t1;
    cudaEventCreate(&t0);
    cudaEventCreate(&t1);
    cudaDeviceProp prop;
    cudaGetDeviceProperties(&prop, 0);
    const int reps = 20;
    float ms = 0;
    for (int pass = 0; pass < 2; ++pass) {  // 0: warm-up
        cudaEventRecord(t0);
        for (int r = 0; r < reps; ++r) cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice);
        cudaEventRecord(t1);
        cudaEventSynchronize(t1);
    }
    cudaEventElapsedTime(&ms, t0, t1);
    const double memcpyGBs = 2.0 * bytes * reps / (ms * 1e-3) / 1e9;
    const int blocks = prop.multiProcessorCount * 8;
    for (int pass = 0; pass < 2; ++pass) {
        cudaEventRecord(t0);
        for (int r = 0; r < reps; ++r) copyKernel<<<blocks, 256>>>(a, b, n);
        cudaEventRecord(t1);
        cudaEventSynchronize(t1);
    }
    cudaEventElapsedTime(&ms, t0, t1);
    const double kernelGBs = 2.0 * bytes * reps / (ms * 1e-3) / 1e9;
    std::printf("{\"device\": \"%s\", \"memcpy_d2d_GBps\": %.1f, \"copy_kernel_GBps\": %.1f}\n",
                prop.name, memcpyGBs, kernelGBs);
    return 0;
}
