// Renderer: draws one frame of particles into an offscreen framebuffer of fixed size and reads it
// back. Fluid particles are lit sphere impostors coloured by a field; each boundary is drawn as its
// triangles (opaque walls or glass, placed by its rigid transform) or as its samples (grey
// impostors), in both cases only the walls whose fluid side faces the eye where opaque; then a
// colour bar with labelled values and optional text lines. Reads the simulation only through FluidView
// (render/particle_pack.h): on the CUDA backend the vertex buffer is a CUDA-mapped GL buffer, on the CPU
// backend it is uploaded. Needs a current GL 4.3 context (render/egl_context.h).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/image.h"
#include "render/particle_pack.h"
#include "sim/boundary/boundary_triangles.h"
#include "sim/boundary/rigid_motion.h"

namespace orilla::render {

// How one boundary is drawn (docs/rendering.md, "Boundaries"). Auto reads as Samples.
struct BoundaryLook {
    BoundaryDraw draw = BoundaryDraw::Samples;
    Vec3 color{0.62f, 0.62f, 0.64f};  // walls (samples stay grey: the method pictures' look)
    bool ownColor = false;            // the colour wins over a mesh material's
};

struct FrameStyle {
    ColorField field = ColorField::Velocity;
    float rangeMin = 0.f, rangeMax = 1.f;  // colour scalar at the ends of the map
    std::string barTitle;                  // e.g. "velocity [m/s]"
    bool colorBar = true;
    bool uniformFluid = false;             // the field is unavailable: one colour, barTitle says why
    std::vector<std::string> textLines;    // top left (the plain overlay without ImGui)
    bool surface = false;  // screen-space fluid surface instead of coloured spheres
    // Surface mode: the water's look (sim/scene.h RenderDesc), the tint by the field, and the
    // rho / rho0 below which a particle is spray (0: none).
    bool surfaceField = false;
    Vec3 waterColor{0.05f, 0.25f, 0.45f};
    Vec3 absorption{14.f, 5.f, 2.5f};
    float sprayBelow = 0.f;
    // The image the water reflects (render.environment: equirectangular, z up); empty: the sky
    // gradient over the background.
    std::string environment;
    // Per boundary id; a boundary past the end of the list is drawn as its samples (a bare style
    // draws the method pictures' look; the scene's look comes from app::sceneLook).
    std::vector<BoundaryLook> boundaries;
    float glassOpacity = 0.18f;
    Vec3 background{0.11f, 0.12f, 0.14f};
    std::optional<Vec3> lightDirection;  // world, towards the key light; unset: from the upper
                                         // left behind the eye (view space (-0.4, 0.6, 1))
    // With a world light: a shadow map from it (the opaque walls the camera draws and the fluid
    // spheres cast; walls, floor and fluid receive). The headlight casts none.
    bool shadows = true;
    // Impostors as point sprites where no particle can come near the eye (Renderer::impostors;
    // render.point_sprites), else instanced quads; where the sprites are small, the fluid's as
    // compute splats (render.compute_splats).
    bool pointSprites = true;
    bool computeSplats = true;
};

// How the sphere impostors are drawn (docs/rendering.md, "What is drawn"): every one gives the
// pixels of the ray-sphere intersection through the pixel centres.
enum class Impostors {
    Quads,    // an instanced quad a particle, the fragment's ray through the quad
    Sprites,  // a point sprite a particle (no particle near the eye)
    Splats,   // the fluid's rasterised by a compute shader, a thread a particle (small sprites)
};

// Wall time of the parts of the last frame [ms]. impostorMs is GPU time (timer query); impostors
// how the fluid's were drawn.
// passMs: the GPU time of each of the frame's passes (timestamp queries, in order: "shadow",
// "fluid", ...; docs/rendering.md, "Timings").
struct FrameTimings {
    double packMs = 0, mapMs = 0, unmapMs = 0, uploadMs = 0, impostorMs = 0, readbackMs = 0;
    Impostors impostors = Impostors::Quads;
    std::vector<std::pair<std::string, double>> passMs;
};
const char* impostorsName(Impostors kind);  // "quads", "sprites", "splats"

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

    // Boundary samples: positions, their fluid-side unit normals, boundary ids and radius.
    void setBoundary(const std::vector<Vec4>& positions, const std::vector<Vec3>& normals,
                     const std::vector<int>& boundaryIds, float radius);
    // Every boundary's triangles in its own frame (index = boundary id), uploaded once; each is
    // placed by setWallPoses (the identity until then).
    void setWalls(const std::vector<BoundaryTriangles>& walls);
    // The boundaries' rigid transforms now (per frame: one 4x4 matrix each, nothing uploaded).
    void setWallPoses(const std::vector<RigidMotion>& poses);
    // Packs this frame's fluid particles (positions + field) into the vertex buffer: through
    // CUDA-GL interop on the CUDA backend when the GL device is the CUDA device, else a host copy.
    void setFluid(Backend backend, const FluidView& fluid, ColorField field, float restDensity,
                  float radius);
    // The fluid already packed on the host (packFluid's layout), e.g. by a simulation thread.
    // Without densities no particle is spray.
    void setPackedFluid(const std::vector<Vec4>& packed, float radius);
    // Where the fluid can be (the simulation's domain): what lets the impostors be point sprites.
    // Without it they are quads.
    void setParticleBounds(Vec3 lo, Vec3 hi);
    // How this camera's impostors are drawn: point sprites where every sprite the bounds can hold
    // (at their nearest point, stretched at the frame's corner) fits the GL's largest point size,
    // the fluid's splats where it spans at most kMaxSplatSide pixels; else quads.
    Impostors impostors(const Camera& camera, const FrameStyle& style) const;
    static constexpr float kMaxSplatSide = 24.f;
    // Decodes FrameStyle::environment's image now (draw() does when the path changes): throws
    // Error naming render.environment and the file, so a command can fail before its outputs.
    void setEnvironment(const std::string& path);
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
    // Host arrays -> the buffer (relativeDensity null: the densities there stay).
    void uploadFluid(const Vec4* packed, const float* relativeDensity, int n);
    void drawScreen(const Camera& camera, const FrameStyle& style);
    // spray: 0 every fluid particle, 1 all but the spray (the surface's passes), 2 the spray only.
    void drawParticles(const Camera& camera, const FrameStyle& style, int output, bool boundary,
                       int spray = 0);
    // The fluid as compute splats (splat.comp, splat_resolve.frag) into the bound framebuffer.
    void drawSplats(const Camera& camera, const FrameStyle& style, int output, int spray, float radius,
                    bool uniformColor, Vec3 color);
    void drawShadowSplats(const Mat4& lightView, const Mat4& lightProj);
    void setSphereUniforms(const class ShaderProgram& p, const Camera& camera, const FrameStyle& style,
                           int output) const;
    void bindFluidStorage() const;
    void dispatchOverFluid() const;
    bool fluidFitsStorageBlock() const;  // the packed particles within one storage block
    // The largest side of a sprite in pixels (infinite where the bounds forbid sprites).
    float largestSpriteSide(const Camera& camera) const;
    void drawSurface(const Camera& camera, const FrameStyle& style);
    // A GPU timestamp after the pass just issued (name), and the frame's pass times from them.
    void markPass(const char* name);
    void readPassTimes();
    void drawWalls(const Camera& camera, const FrameStyle& style, bool glass);
    void setLight(const class ShaderProgram& p, const Camera& camera, const FrameStyle& style) const;
    bool renderShadowMap(const Camera& camera, const FrameStyle& style);
    void setShadows(const class ShaderProgram& p, const Camera& camera) const;

    int m_width, m_height;
    unsigned m_fbo = 0, m_color = 0, m_depth = 0;
    unsigned m_packBuffer = 0;  // readColor's pixel-pack buffer (the driver's DMA target)
    unsigned m_fluidVao = 0, m_fluidVbo = 0, m_boundaryVao = 0, m_boundaryVbo = 0;
    unsigned m_fluidPointVao = 0, m_boundaryPointVao = 0;  // the same buffers, one vertex a particle
    float m_maxPointSize = 1;
    int64_t m_maxStorageBlock = 0;  // GL_MAX_SHADER_STORAGE_BLOCK_SIZE
    bool m_haveBounds = false;
    Vec3 m_boundsLo, m_boundsHi;          // setParticleBounds
    Vec3 m_samplesLo{}, m_samplesHi{};    // the boundary samples'
    unsigned m_screenVao = 0, m_screenVbo = 0, m_query = 0;
    static constexpr int kPassMarks = 12;
    unsigned m_passQueries[kPassMarks] = {};
    const char* m_passNames[kPassMarks] = {};
    int m_passMarks = 0;
    int m_fluidCount = 0, m_fluidCapacity = 0, m_boundaryCount = 0;
    float m_fluidRadius = 0, m_boundaryRadius = 0;
    int m_boundaryIds = 0;  // 1 + the largest boundary id among the samples
    std::unique_ptr<class ShaderProgram> m_impostor, m_screen, m_smooth, m_composite, m_wall;
    // Compute splats (created on first use): the programs and the per-pixel buffers (nearest
    // depth, winner, thickness's two sums).
    std::unique_ptr<class ShaderProgram> m_splat, m_splatResolve;
    unsigned m_splatBuffers[3] = {0, 0, 0};
    // Walls: one vertex and index buffer for all boundaries, a range and a pose per boundary.
    struct Wall {
        int firstIndex = 0, count = 0;
        bool fluidInside = true, twoSided = false;
    };
    std::vector<Wall> m_walls;
    std::vector<std::pair<Vec3, Vec3>> m_wallBounds;  // per boundary, in its own frame
    // The shadow map (created on first use) and this frame's light matrices.
    unsigned m_shadowFbo = 0, m_shadowTex = 0;
    bool m_shadowsOn = false;
    Mat4 m_lightView, m_lightProj;
    float m_shadowOffset = 0;
    std::unique_ptr<class ShaderProgram> m_shadowSphere, m_shadowWall, m_shadowSplat, m_shadowSplatResolve;
    unsigned m_shadowSplatBuffer = 0;  // per texel the casters' nearest depth (shadow_splat.comp)
    std::vector<Mat4> m_wallPoses;
    unsigned m_wallVao = 0, m_wallVbo = 0, m_wallEbo = 0;
    // Screen-space surface targets (created on first use): scene without fluid, fluid eye depth,
    // thickness, two smoothing buffers.
    struct Target {
        unsigned fbo = 0, color = 0, depth = 0;
    };
    Target m_scene, m_fluidDepth, m_thickness, m_smoothed[2];
    unsigned m_emptyVao = 0;
    unsigned m_environmentTex = 0;  // FrameStyle::environment, decoded when it changes
    std::string m_environmentPath;
    Target makeTarget(unsigned colorFormat, bool depth);
    std::vector<Vec4> m_host;
    std::vector<float> m_hostDensity;
    int m_bulkDensities = 0;  // the buffer's first densities hold kBulkDensity (setPackedFluid)
    FrameTimings m_timings;
    struct Interop;
    std::unique_ptr<Interop> m_interop;
    bool m_interopActive = false, m_interopTried = false;
    std::string m_interopNote;
};

}  // namespace orilla::render
