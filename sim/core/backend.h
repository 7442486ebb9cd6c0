// Where a simulation runs. The CPU backend is always built; the CUDA backend exists when the build
// found nvcc (ORILLA_WITH_CUDA) and a device is present at run time.
#pragma once

#include <string>

namespace orilla {

enum class Backend { Cpu, Cuda };

// Built with CUDA and at least one usable device.
bool cudaAvailable();
// The CUDA device's free memory in bytes now (0 without a device).
size_t cudaFreeMemoryBytes();
// Threads the CUDA device holds at once: its multiprocessors x threads per multiprocessor (0
// without a device).
int cudaResidentThreads();
// Parses "cpu" | "cuda" | "auto" ("auto" picks CUDA when available); throws Error otherwise.
Backend parseBackend(const std::string& name);
const char* backendName(Backend b);
// Threads the CPU backend uses: ORILLA_THREADS if set, else the hardware concurrency.
int cpuThreadCount();
// A short description of the device ("CPU, 2 threads" or "NVIDIA H100 80GB HBM3").
std::string deviceDescription(Backend b);

}  // namespace orilla
