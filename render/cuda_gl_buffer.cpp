#include "render/cuda_gl_buffer.h"

#include <cuda_gl_interop.h>
#include <cuda_runtime.h>

#include <string>

#include "sim/core/error.h"

namespace orilla::render {

namespace {
void check(cudaError_t e, const char* what) {
    if (e != cudaSuccess) throw Error(std::string("CUDA-GL interop: ") + what + ": " + cudaGetErrorString(e));
}
}  // namespace

CudaGlBuffer::CudaGlBuffer(unsigned glBuffer) {
    cudaGraphicsResource_t r = nullptr;
    check(cudaGraphicsGLRegisterBuffer(&r, glBuffer, cudaGraphicsRegisterFlagsWriteDiscard),
          "cudaGraphicsGLRegisterBuffer");
    m_resource = r;
}

CudaGlBuffer::~CudaGlBuffer() {
    if (m_resource) cudaGraphicsUnregisterResource(static_cast<cudaGraphicsResource_t>(m_resource));
}

void* CudaGlBuffer::map() {
    cudaGraphicsResource_t r = static_cast<cudaGraphicsResource_t>(m_resource);
    check(cudaGraphicsMapResources(1, &r, 0), "cudaGraphicsMapResources");
    void* p = nullptr;
    size_t bytes = 0;
    check(cudaGraphicsResourceGetMappedPointer(&p, &bytes, r), "cudaGraphicsResourceGetMappedPointer");
    return p;
}

void CudaGlBuffer::unmap() {
    cudaGraphicsResource_t r = static_cast<cudaGraphicsResource_t>(m_resource);
    check(cudaGraphicsUnmapResources(1, &r, 0), "cudaGraphicsUnmapResources");
}

void CudaGlBuffer::synchronize() { check(cudaDeviceSynchronize(), "cudaDeviceSynchronize"); }

}  // namespace orilla::render
