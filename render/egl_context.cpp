#include "render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "render/gl.h"
#include "sim/core/error.h"

namespace orilla::render {

namespace {

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

template <class F>
F proc(const char* name) {
    F f = reinterpret_cast<F>(eglGetProcAddress(name));
    if (!f) throw Error(std::string("EGL: ") + name + " is not available (no EGL device platform)");
    return f;
}

std::string eglErrorText() {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "EGL error 0x%04x", eglGetError());
    return buf;
}

}  // namespace

void glCheck(const char* what) {
    const GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        char buf[32];
        std::snprintf(buf, sizeof(buf), "0x%04x", e);
        throw Error(std::string("OpenGL error ") + buf + " in " + what);
    }
}

EglContext::EglContext() {
    // The device platform: EGL_EXT_device_enumeration (or EGL_EXT_device_base, which includes it)
    // and EGL_EXT_platform_device. A client-extension string that omits them while the entry
    // points resolve is accepted too: the entry points are what the code below needs.
    const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    const bool listed = (hasExtension(clientExt, "EGL_EXT_device_enumeration") ||
                         hasExtension(clientExt, "EGL_EXT_device_base")) &&
                        hasExtension(clientExt, "EGL_EXT_platform_device");
    const bool resolvable = eglGetProcAddress("eglQueryDevicesEXT") &&
                            eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!listed && !resolvable)
        throw Error(std::string("EGL: no device platform (EGL_EXT_device_enumeration / "
                                "EGL_EXT_platform_device missing; client extensions: ") +
                    (clientExt ? clientExt : "none") +
                    "): install an EGL driver (NVIDIA, or Mesa's libegl-mesa0)");
    auto queryDevices = proc<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
    auto queryDeviceString = proc<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
    auto getPlatformDisplay = proc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");

    EGLint count = 0;
    if (!queryDevices(0, nullptr, &count) || count <= 0)
        throw Error("EGL: no EGL device found (no GPU driver and no Mesa software device)");
    std::vector<EGLDeviceEXT> devices(count);
    queryDevices(count, devices.data(), &count);
    auto queryDeviceAttrib = reinterpret_cast<PFNEGLQUERYDEVICEATTRIBEXTPROC>(
        eglGetProcAddress("eglQueryDeviceAttribEXT"));
    auto isSoftware = [&](EGLDeviceEXT d) {
        return hasExtension(queryDeviceString(d, EGL_EXTENSIONS), "EGL_MESA_device_software");
    };
    // The CUDA device behind an NVIDIA EGL device (EGL_NV_device_cuda), -1 if none: interop needs
    // the GL context on the device the simulation runs on (the CUDA runtime's device 0).
    auto cudaDevice = [&](EGLDeviceEXT d) {
        EGLAttrib v = -1;
        if (queryDeviceAttrib && hasExtension(queryDeviceString(d, EGL_EXTENSIONS), "EGL_NV_device_cuda") &&
            queryDeviceAttrib(d, EGL_CUDA_DEVICE_NV, &v))
            return int(v);
        return -1;
    };
    int pick = -1;
    if (const char* env = std::getenv("ORILLA_EGL_DEVICE"); env && *env) {
        pick = std::atoi(env);
        if (pick < 0 || pick >= count)
            throw Error("ORILLA_EGL_DEVICE=" + std::string(env) + ": there are " +
                        std::to_string(count) + " EGL devices");
    } else {
        for (int i = 0; i < count && pick < 0; ++i)
            if (cudaDevice(devices[i]) == 0) pick = i;
        for (int i = 0; i < count && pick < 0; ++i)
            if (!isSoftware(devices[i])) pick = i;
        if (pick < 0) pick = 0;
    }
    m_software = isSoftware(devices[pick]);
    const int cuda = cudaDevice(devices[pick]);

    EGLDisplay display = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[pick], nullptr);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor))
        throw Error("EGL: cannot initialise the display of device " + std::to_string(pick) + " (" +
                    eglErrorText() + ")");
    m_display = display;
    if (!eglBindAPI(EGL_OPENGL_API)) throw Error("EGL: desktop OpenGL is not supported (" + eglErrorText() + ")");

    // No surface: rendering goes to our framebuffer object. A 1x1 pbuffer where the driver lacks
    // surfaceless contexts.
    const bool surfaceless =
        hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context");
    const EGLint configAttribs[] = {EGL_SURFACE_TYPE, surfaceless ? 0 : EGL_PBUFFER_BIT,
                                    EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config;
    EGLint configs = 0;
    if (!eglChooseConfig(display, configAttribs, &config, 1, &configs) || configs < 1)
        throw Error("EGL: no OpenGL configuration on this device (" + eglErrorText() + ")");
    const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
    if (context == EGL_NO_CONTEXT)
        throw Error("EGL: the device offers no OpenGL 4.3 core context (" + eglErrorText() +
                    "); the renderer needs GL 4.3");
    m_context = context;
    EGLSurface surface = EGL_NO_SURFACE;
    if (!surfaceless) {
        const EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        surface = eglCreatePbufferSurface(display, config, pb);
    }
    if (!eglMakeCurrent(display, surface, surface, context))
        throw Error("EGL: cannot make the context current (" + eglErrorText() + ")");

    GLint glMajor = 0, glMinor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &glMajor);
    glGetIntegerv(GL_MINOR_VERSION, &glMinor);
    if (glMajor * 10 + glMinor < 43)
        throw Error("OpenGL " + std::to_string(glMajor) + "." + std::to_string(glMinor) +
                    " context: the renderer needs 4.3 core");
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    m_description = std::string(renderer ? renderer : "?") + " (OpenGL " + (version ? version : "?") +
                    ", EGL device " + std::to_string(pick) + " of " + std::to_string(count) +
                    (cuda >= 0 ? ", CUDA device " + std::to_string(cuda) : std::string()) + ")";
}

EglContext::~EglContext() {
    EGLDisplay display = static_cast<EGLDisplay>(m_display);
    if (!display) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (m_context) eglDestroyContext(display, static_cast<EGLContext>(m_context));
    eglTerminate(display);
}

}  // namespace orilla::render
