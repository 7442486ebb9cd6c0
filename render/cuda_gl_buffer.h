// CUDA-GL interop on one GL buffer object: registered once (cudaGraphicsGLRegisterBuffer, write-
// discard), mapped per frame so that a CUDA kernel writes the vertices in place. Built only with
// the CUDA backend; keeps cuda_runtime.h and GL headers out of its users.
#pragma once

namespace orilla::render {

class CudaGlBuffer {
public:
    explicit CudaGlBuffer(unsigned glBuffer);  // throws Error (e.g. the GL device is not a CUDA one)
    ~CudaGlBuffer();
    CudaGlBuffer(const CudaGlBuffer&) = delete;
    CudaGlBuffer& operator=(const CudaGlBuffer&) = delete;

    void* map();  // device pointer to the buffer's storage, valid until unmap()
    void unmap();
    static void synchronize();  // cudaDeviceSynchronize (timings)

private:
    void* m_resource = nullptr;
};

}  // namespace orilla::render
