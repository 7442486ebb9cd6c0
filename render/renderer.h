// Renderer: draws one frame of particles into an offscreen framebuffer of fixed size and reads it
// back. Fluid particles are lit sphere impostors coloured by a field, boundary samples grey context
// (only the walls whose fluid side faces the eye), then a colour bar with labelled values and
// optional text lines. Reads the simulation only through FluidView (render/particle_pack.h): on the
// CUDA backend the vertex buffer is a CUDA-mapped GL buffer, on the CPU backend it is uploaded.
// Needs a current GL 4.3 context (render/egl_context.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/image.h"
#include "render/particle_pack.h"

namespace orilla::render {

struct FrameStyle {
    ColorField field = ColorField::Velocity;
    float rangeMin = 0.f, rangeMax = 1.f;  // colour scalar at the ends of the map
    std::string barTitle;                  // e.g. "velocity [m/s]"
    bool colorBar = true;
    bool uniformFluid = false;             // the field is unavailable: one colour, barTitle says why
    std::vector<std::string> textLines;    // top left (the plain overlay without ImGui)
    bool surface = false;  // screen-space fluid surface instead of coloured spheres (no field)
};

// Wall time of the parts of the last frame [ms]. impostorMs is GPU time (timer query).
struct FrameTimings {
    double packMs = 0, mapMs = 0, unmapMs = 0, uploadMs = 0, impostorMs = 0, readbackMs = 0;
};

struct ColorBarTick {
    float value;
    float y;            // pixel row of the tick (the centre of its label)
    std::string label;  // printf %.4g of value
};
struct ColorBarLayout {
    int x0, y0, x1, y1;  // bar rectangle in pixels, top-left origin; f = 1 at y0, 0 at y1
    int textScale;
    std::vector<ColorBarTick> ticks;
};
ColorBarLayout colorBarLayout(int width, int height, float lo, float hi);

class Renderer {
public:
    Renderer(int width, int height);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    int width() const { return m_width; }
    int height() const { return m_height; }

    // Static context: boundary sample positions, their fluid-side unit normals and radius.
    void setBoundary(const std::vector<Vec4>& positions, const std::vector<Vec3>& normals,
                     float radius);
    // Packs this frame's fluid particles (positions + field) into the vertex buffer: through
    // CUDA-GL interop on the CUDA backend when the GL device is the CUDA device, else a host copy.
    void setFluid(Backend backend, const FluidView& fluid, ColorField field, float restDensity,
                  float radius);
    // The fluid already packed on the host (packFluid's layout), e.g. by a simulation thread.
    void setPackedFluid(const std::vector<Vec4>& packed, float radius);
    unsigned framebuffer() const { return m_fbo; }  // the offscreen target draw() fills
    // Draws into the framebuffer; overlay callbacks may draw after it (same framebuffer bound).
    void draw(const Camera& camera, const FrameStyle& style);
    Image readColor();
    std::vector<float> readDepth();  // rows top to bottom, values in [0, 1]

    const FrameTimings& timings() const { return m_timings; }
    bool usesInterop() const { return m_interopActive; }
    const std::string& interopNote() const { return m_interopNote; }  // why it is off

    void bindFramebuffer();

private:
    void ensureFluidCapacity(int n);
    void drawScreen(const Camera& camera, const FrameStyle& style);
    void drawParticles(const Camera& camera, const FrameStyle& style, int output, bool boundary);
    void drawSurface(const Camera& camera, const FrameStyle& style);

    int m_width, m_height;
    unsigned m_fbo = 0, m_color = 0, m_depth = 0;
    unsigned m_fluidVao = 0, m_fluidVbo = 0, m_boundaryVao = 0, m_boundaryVbo = 0;
    unsigned m_screenVao = 0, m_screenVbo = 0, m_query = 0;
    int m_fluidCount = 0, m_fluidCapacity = 0, m_boundaryCount = 0;
    float m_fluidRadius = 0, m_boundaryRadius = 0;
    std::unique_ptr<class ShaderProgram> m_impostor, m_screen, m_smooth, m_composite;
    // Screen-space surface targets (created on first use): scene without fluid, fluid eye depth,
    // thickness, two smoothing buffers.
    struct Target {
        unsigned fbo = 0, color = 0, depth = 0;
    };
    Target m_scene, m_fluidDepth, m_thickness, m_smoothed[2];
    unsigned m_emptyVao = 0;
    Target makeTarget(unsigned colorFormat, bool depth);
    std::vector<Vec4> m_host;
    FrameTimings m_timings;
    struct Interop;
    std::unique_ptr<Interop> m_interop;
    bool m_interopActive = false, m_interopTried = false;
    std::string m_interopNote;
};

}  // namespace orilla::render
