// Backend selection, device memory and the CUDA helpers of parallel.h. Compiled by nvcc in a
// CUDA build (ORILLA_WITH_CUDA), by the host compiler otherwise.
#include "sim/core/backend.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <thread>

#include "sim/core/error.h"
#include "sim/core/memory.h"
#include "sim/core/parallel.h"

#if defined(ORILLA_WITH_CUDA)
#include <cuda_runtime.h>
#endif

namespace orilla {

bool cudaAvailable() {
#if defined(ORILLA_WITH_CUDA)
    static const bool available = [] {
        int count = 0;
        return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
    }();
    return available;
#else
    return false;
#endif
}

size_t cudaFreeMemoryBytes() {
#if defined(ORILLA_WITH_CUDA)
    size_t free = 0, total = 0;
    if (cudaAvailable() && cudaMemGetInfo(&free, &total) == cudaSuccess) return free;
#endif
    return 0;
}

int cudaResidentThreads() {
#if defined(ORILLA_WITH_CUDA)
    int dev = 0;
    cudaDeviceProp prop{};
    if (cudaAvailable() && cudaGetDevice(&dev) == cudaSuccess &&
        cudaGetDeviceProperties(&prop, dev) == cudaSuccess)
        return prop.multiProcessorCount * prop.maxThreadsPerMultiProcessor;
#endif
    return 0;
}

Backend parseBackend(const std::string& name) {
    if (name == "cpu") return Backend::Cpu;
    if (name == "cuda") {
#if !defined(ORILLA_WITH_CUDA)
        throw Error("--backend cuda: this build of orilla has no CUDA backend (nvcc was not found "
                    "at configure time)");
#endif
        if (!cudaAvailable()) throw Error("--backend cuda: no CUDA device is available");
        return Backend::Cuda;
    }
    if (name == "auto") return cudaAvailable() ? Backend::Cuda : Backend::Cpu;
    throw Error("--backend: expected cpu, cuda or auto, got '" + name + "'");
}

const char* backendName(Backend b) { return b == Backend::Cuda ? "cuda" : "cpu"; }

int cpuThreadCount() {
    if (const char* env = std::getenv("ORILLA_THREADS")) {
        int n = std::atoi(env);
        if (n >= 1) return n;
    }
    unsigned hw = std::thread::hardware_concurrency();
    return hw ? static_cast<int>(hw) : 1;
}

std::string deviceDescription(Backend b) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda) {
        int dev = 0;
        cudaDeviceProp prop{};
        if (cudaGetDevice(&dev) == cudaSuccess && cudaGetDeviceProperties(&prop, dev) == cudaSuccess)
            return prop.name;
        return "CUDA device";
    }
#endif
    (void)b;
    const int n = cpuThreadCount();
    return "CPU, " + std::to_string(n) + (n == 1 ? " thread" : " threads");
}

[[noreturn]] void throwNoCuda(const char* name) {
    throw Error(std::string("pass '") + name + "': the CUDA backend is not compiled into this " +
                "translation unit");
}

// ---------------------------------------------------------------------------------------------
// [SECTION] memory
namespace memory {
namespace {
std::atomic<size_t> g_current[2], g_peak[2];
int slot(Backend b) { return b == Backend::Cuda ? 1 : 0; }
void track(Backend b, long long delta) {
    size_t now = g_current[slot(b)].fetch_add(static_cast<size_t>(delta)) + delta;
    size_t peak = g_peak[slot(b)].load();
    while (now > peak && !g_peak[slot(b)].compare_exchange_weak(peak, now)) {
    }
}
}  // namespace

void* allocate(Backend b, size_t bytes) {
    void* p = nullptr;
    if (b == Backend::Cuda) {
#if defined(ORILLA_WITH_CUDA)
        CUDA_CHECK(cudaMalloc(&p, bytes));
#else
        throwNoCuda("allocate");
#endif
    } else {
        p = ::operator new(bytes, std::align_val_t(64));
    }
    track(b, static_cast<long long>(bytes));
    return p;
}

void release(Backend b, void* p, size_t bytes) {
    if (!p) return;
    if (b == Backend::Cuda) {
#if defined(ORILLA_WITH_CUDA)
        cudaFree(p);  // never throws from a destructor path
#endif
    } else {
        ::operator delete(p, std::align_val_t(64));
    }
    track(b, -static_cast<long long>(bytes));
}

void copyToHost(Backend b, void* host, const void* src, size_t bytes) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda) return CUDA_CHECK(cudaMemcpy(host, src, bytes, cudaMemcpyDeviceToHost));
#endif
    (void)b;
    std::memcpy(host, src, bytes);
}
void copyFromHost(Backend b, void* dst, const void* host, size_t bytes) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda) return CUDA_CHECK(cudaMemcpy(dst, host, bytes, cudaMemcpyHostToDevice));
#endif
    (void)b;
    std::memcpy(dst, host, bytes);
}
void copyWithin(Backend b, void* dst, const void* src, size_t bytes) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda)
        return CUDA_CHECK(cudaMemcpy(dst, src, bytes, cudaMemcpyDeviceToDevice));
#endif
    (void)b;
    std::memcpy(dst, src, bytes);
}
void zero(Backend b, void* p, size_t bytes) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda) return CUDA_CHECK(cudaMemset(p, 0, bytes));
#endif
    (void)b;
    std::memset(p, 0, bytes);
}
void synchronize(Backend b) {
#if defined(ORILLA_WITH_CUDA)
    if (b == Backend::Cuda) CUDA_CHECK(cudaDeviceSynchronize());
#endif
    (void)b;
}
size_t currentBytes(Backend b) { return g_current[slot(b)].load(); }
size_t peakBytes(Backend b) { return g_peak[slot(b)].load(); }
void resetPeak(Backend b) { g_peak[slot(b)].store(g_current[slot(b)].load()); }
}  // namespace memory

// ---------------------------------------------------------------------------------------------
// [SECTION] CUDA helpers of parallel.h
#if defined(ORILLA_WITH_CUDA)
void cudaCheck(cudaError_t err, const char* what, const char* file, int line) {
    if (err != cudaSuccess)
        throw Error(std::string("CUDA error in ") + what + " (" + file + ":" +
                    std::to_string(line) + "): " + cudaGetErrorString(err));
}

void cudaAfterLaunch(const char* name) {
    cudaError_t err = cudaGetLastError();
#if !defined(NDEBUG)
    if (err == cudaSuccess) err = cudaDeviceSynchronize();  // debug: failures name the pass
#endif
    if (err != cudaSuccess)
        throw Error(std::string("CUDA pass '") + name + "' failed: " + cudaGetErrorString(err));
}

void* cudaReduceScratch(size_t bytes, void** pinnedHost) {
    static void* device = nullptr;
    static void* pinned = nullptr;
    static size_t capacity = 0;
    if (bytes > capacity) {
        if (device) cudaFree(device);
        if (pinned) cudaFreeHost(pinned);
        capacity = bytes < (1u << 20) ? (1u << 20) : bytes;
        CUDA_CHECK(cudaMalloc(&device, capacity));
        CUDA_CHECK(cudaMallocHost(&pinned, capacity));
    }
    *pinnedHost = pinned;
    return device;
}

cudaEvent_t cudaReduceEvent() {
    static cudaEvent_t event = [] {
        cudaEvent_t e;
        CUDA_CHECK(cudaEventCreateWithFlags(&e, cudaEventDisableTiming));
        return e;
    }();
    return event;
}
#endif

}  // namespace orilla
