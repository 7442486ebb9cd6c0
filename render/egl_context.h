// A headless OpenGL 4.3 core context through the EGL device platform (EGL_EXT_device_enumeration +
// EGL_EXT_platform_device): no X, no Wayland, no window. The same code runs on the NVIDIA driver and
// on Mesa's llvmpipe (EGL_MESA_device_software). Knows nothing about particles.
#pragma once

#include <string>

namespace orilla::render {

class EglContext {
public:
    // Picks the EGL device of CUDA device 0 (EGL_NV_device_cuda), else the first hardware device,
    // else a software one (ORILLA_EGL_DEVICE=<index> overrides); makes
    // the context current on this thread. Throws Error with what is missing.
    EglContext();
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    const std::string& description() const { return m_description; }  // "NVIDIA ... (GL 4.6...)"
    bool software() const { return m_software; }

private:
    void* m_display = nullptr;
    void* m_context = nullptr;
    std::string m_description;
    bool m_software = false;
};

}  // namespace orilla::render
