#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>

#include "render/colormap.h"
#include "render/gl.h"
#include "render/shader.h"
#include "sim/core/error.h"
#include "sim/core/memory.h"

#if defined(ORILLA_WITH_CUDA)
#include "render/cuda_gl_buffer.h"
#endif

#include <stb/stb_easy_font.h>

namespace orilla::render {

// [SECTION] helpers ---------------------------------------------------------------------------

namespace {

double nowMs() {
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

struct ScreenVertex {
    float x, y;
    float r, g, b, a;  // a < 0: colour-mapped, r = map coordinate
};

// Appends `text` at pixel (x, y) (top-left of the text), scaled, as triangles.
void appendText(std::vector<ScreenVertex>& out, const std::string& text, float x, float y,
                float scale, float r, float g, float b) {
    static char buffer[1 << 16];
    const int quads = stb_easy_font_print(0, 0, const_cast<char*>(text.c_str()), nullptr, buffer,
                                          sizeof(buffer));
    struct V { float x, y, z; unsigned char c[4]; };
    const V* v = reinterpret_cast<const V*>(buffer);
    for (int q = 0; q < quads; ++q) {
        const V* c = v + 4 * q;
        const int order[6] = {0, 1, 2, 0, 2, 3};
        for (int k : order) out.push_back({x + c[k].x * scale, y + c[k].y * scale, r, g, b, 1.f});
    }
}

float textWidth(const std::string& text, float scale) {
    return stb_easy_font_width(const_cast<char*>(text.c_str())) * scale;
}

// Text with a one-pixel dark shadow, readable on any background.
void appendLabel(std::vector<ScreenVertex>& out, const std::string& text, float x, float y, float scale) {
    appendText(out, text, x + scale, y + scale, scale, 0.f, 0.f, 0.f);
    appendText(out, text, x, y, scale, 0.95f, 0.95f, 0.95f);
}

void setColormap(const ShaderProgram& p) {
    float table[kColormapSize * 3];
    for (int i = 0; i < kColormapSize; ++i) {
        table[3 * i] = kViridis[i].x;
        table[3 * i + 1] = kViridis[i].y;
        table[3 * i + 2] = kViridis[i].z;
    }
    glUniform3fv(p.uniform("uColormap"), kColormapSize, table);
}

constexpr float kBoundaryGrey[3] = {0.62f, 0.62f, 0.64f};

struct WallVertex {
    float position[3], normal[3], color[4];
};

// The boundary's transform x = R(q) (x_ref - pivot_ref) + pivot (RigidMotion::toWorld) as a
// column-major matrix: the reference axes turned into the world, the reference origin's image.
Mat4 poseMatrix(const RigidMotion& m) {
    Mat4 a = Mat4::identity();
    if (!m.moved) return a;
    for (int c = 0; c < 3; ++c) {
        Vec3 axis;
        componentRef(axis, c) = 1.f;
        const Vec3 d = m.directionToWorld(axis);
        a.at(0, c) = d.x;
        a.at(1, c) = d.y;
        a.at(2, c) = d.z;
    }
    const Vec3 t = m.toWorld(Vec3{});
    a.at(0, 3) = t.x;
    a.at(1, 3) = t.y;
    a.at(2, 3) = t.z;
    return a;
}

// The inverse of a rigid transform (rotation and translation): R^T, -R^T t.
Mat4 rigidInverse(const Mat4& a) {
    Mat4 r = Mat4::identity();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r.at(i, j) = a.at(j, i);
    for (int i = 0; i < 3; ++i)
        r.at(i, 3) = -(r.at(i, 0) * a.at(0, 3) + r.at(i, 1) * a.at(1, 3) + r.at(i, 2) * a.at(2, 3));
    return r;
}

constexpr int kShadowMapSize = 2048;

BoundaryLook lookOf(const FrameStyle& style, size_t b) {
    BoundaryLook l = b < style.boundaries.size() ? style.boundaries[b] : BoundaryLook{};
    if (l.draw == BoundaryDraw::Auto) l.draw = BoundaryDraw::Samples;
    return l;
}

}  // namespace

ColorBarLayout colorBarLayout(int width, int height, float lo, float hi) {
    ColorBarLayout l;
    l.textScale = std::max(1, int(std::lround(height / 360.0)));
    const int barWidth = 10 * l.textScale + 6;
    l.x1 = width - 16 * l.textScale;
    l.x0 = l.x1 - barWidth;
    l.y0 = int(height * 0.2);
    l.y1 = int(height * 0.8);
    constexpr int kTicks = 5;
    for (int k = 0; k < kTicks; ++k) {
        const float f = float(k) / (kTicks - 1);
        ColorBarTick t;
        t.value = lo + f * (hi - lo);
        t.y = l.y1 - f * (l.y1 - l.y0);
        char buf[32];
        std::snprintf(buf, sizeof(buf), "%.4g", t.value);
        t.label = buf;
        l.ticks.push_back(t);
    }
    return l;
}

// [SECTION] set-up ----------------------------------------------------------------------------

#if defined(ORILLA_WITH_CUDA)
struct Renderer::Interop {
    CudaGlBuffer buffer;
    explicit Interop(unsigned vbo) : buffer(vbo) {}
};
#else
struct Renderer::Interop {};
#endif

Renderer::Renderer(int width, int height) : m_width(width), m_height(height) {
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxSize);
    if (width > maxSize || height > maxSize)
        throw Error("--size " + std::to_string(width) + "x" + std::to_string(height) +
                    ": larger than this GL device's limit " + std::to_string(maxSize));
    glGenTextures(1, &m_color);
    glBindTexture(GL_TEXTURE_2D, m_color);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, width, height);
    glGenTextures(1, &m_depth);
    glBindTexture(GL_TEXTURE_2D, m_depth);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, width, height);
    glGenFramebuffers(1, &m_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, m_color, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, m_depth, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw Error("OpenGL: the offscreen framebuffer is incomplete");

    m_impostor = std::make_unique<ShaderProgram>("impostor.vert", "impostor.frag");
    m_screen = std::make_unique<ShaderProgram>("screen.vert", "screen.frag");
    m_wall = std::make_unique<ShaderProgram>("wall.vert", "wall.frag");

    // Each particle buffer has two vertex arrays: one vertex a particle (point sprites) and one
    // instance a particle (quads, divisor 1). Fluid: a Vec4 each, then rho / rho0 after the
    // capacity's Vec4s (ensureFluidCapacity sets that pointer); samples: position and normal.
    glGenBuffers(1, &m_fluidVbo);
    glGenBuffers(1, &m_boundaryVbo);
    glGenVertexArrays(1, &m_fluidVao);
    glGenVertexArrays(1, &m_fluidPointVao);
    glGenVertexArrays(1, &m_boundaryVao);
    glGenVertexArrays(1, &m_boundaryPointVao);
    auto vertexArray = [](unsigned vao, unsigned vbo, int vec4s, int divisor) {
        glBindVertexArray(vao);
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        for (int a = 0; a < vec4s; ++a) {
            glEnableVertexAttribArray(a);
            glVertexAttribPointer(a, 4, GL_FLOAT, GL_FALSE, vec4s * sizeof(Vec4),
                                  reinterpret_cast<void*>(a * sizeof(Vec4)));
            glVertexAttribDivisor(a, divisor);
        }
        glVertexAttribDivisor(2, divisor);
    };
    vertexArray(m_fluidVao, m_fluidVbo, 1, 1);
    vertexArray(m_fluidPointVao, m_fluidVbo, 1, 0);
    vertexArray(m_boundaryVao, m_boundaryVbo, 2, 1);
    vertexArray(m_boundaryPointVao, m_boundaryVbo, 2, 0);
    glEnable(GL_PROGRAM_POINT_SIZE);
    GLfloat pointRange[2] = {1, 1};
    glGetFloatv(GL_POINT_SIZE_RANGE, pointRange);
    m_maxPointSize = pointRange[1];
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &m_maxStorageBlock);

    glGenVertexArrays(1, &m_wallVao);
    glGenBuffers(1, &m_wallVbo);
    glGenBuffers(1, &m_wallEbo);
    glBindVertexArray(m_wallVao);
    glBindBuffer(GL_ARRAY_BUFFER, m_wallVbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m_wallEbo);  // part of the VAO's state
    const int sizes[3] = {3, 3, 4};
    const size_t offsets[3] = {offsetof(WallVertex, position), offsetof(WallVertex, normal),
                               offsetof(WallVertex, color)};
    for (int a = 0; a < 3; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, sizeof(WallVertex),
                              reinterpret_cast<void*>(offsets[a]));
    }

    glGenVertexArrays(1, &m_screenVao);
    glGenBuffers(1, &m_screenVbo);
    glBindVertexArray(m_screenVao);
    glBindBuffer(GL_ARRAY_BUFFER, m_screenVbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ScreenVertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(ScreenVertex),
                          reinterpret_cast<void*>(2 * sizeof(float)));
    glBindVertexArray(0);
    glGenQueries(1, &m_query);
    glGenQueries(kPassMarks, m_passQueries);
    glCheck("Renderer set-up");
}

Renderer::~Renderer() {
    m_interop.reset();  // unregister before the buffer goes
    for (Target* t : {&m_scene, &m_fluidDepth, &m_thickness, &m_smoothed[0], &m_smoothed[1]}) {
        if (t->fbo) glDeleteFramebuffers(1, &t->fbo);
        const GLuint tex[] = {t->color, t->depth};
        glDeleteTextures(2, tex);
    }
    if (m_emptyVao) glDeleteVertexArrays(1, &m_emptyVao);
    if (m_splatBuffers[0]) glDeleteBuffers(3, m_splatBuffers);
    if (m_shadowSplatBuffer) glDeleteBuffers(1, &m_shadowSplatBuffer);
    if (m_environmentTex) glDeleteTextures(1, &m_environmentTex);
    if (m_shadowFbo) glDeleteFramebuffers(1, &m_shadowFbo);
    if (m_shadowTex) glDeleteTextures(1, &m_shadowTex);
    glDeleteQueries(1, &m_query);
    glDeleteQueries(kPassMarks, m_passQueries);
    const GLuint buffers[] = {m_fluidVbo, m_boundaryVbo, m_screenVbo, m_wallVbo, m_wallEbo};
    glDeleteBuffers(5, buffers);
    const GLuint arrays[] = {m_fluidVao, m_boundaryVao, m_screenVao, m_wallVao, m_fluidPointVao, m_boundaryPointVao};
    glDeleteVertexArrays(6, arrays);
    if (m_packBuffer) glDeleteBuffers(1, &m_packBuffer);
    glDeleteFramebuffers(1, &m_fbo);
    const GLuint textures[] = {m_color, m_depth};
    glDeleteTextures(2, textures);
}

void Renderer::setBoundary(const std::vector<Vec4>& positions, const std::vector<Vec3>& normals,
                           const std::vector<int>& boundaryIds, float radius) {
    std::vector<Vec4> interleaved;
    interleaved.reserve(2 * positions.size());
    m_boundaryIds = 0;
    m_samplesLo = makeVec3(1e30f, 1e30f, 1e30f), m_samplesHi = makeVec3(-1e30f, -1e30f, -1e30f);
    for (size_t i = 0; i < positions.size(); ++i) {
        m_samplesLo = vmin(m_samplesLo, xyz(positions[i])), m_samplesHi = vmax(m_samplesHi, xyz(positions[i]));
        // w = 1 + the boundary id (exact in a float): the shader draws the boundaries drawn as samples.
        const int id = i < boundaryIds.size() ? boundaryIds[i] : 0;
        m_boundaryIds = std::max(m_boundaryIds, id + 1);
        interleaved.push_back(positions[i]);
        interleaved.push_back(toVec4(i < normals.size() ? normals[i] : Vec3{}, 1.f + float(id)));
    }
    glBindBuffer(GL_ARRAY_BUFFER, m_boundaryVbo);
    glBufferData(GL_ARRAY_BUFFER, interleaved.size() * sizeof(Vec4), interleaved.data(), GL_STATIC_DRAW);
    m_boundaryCount = int(positions.size());
    m_boundaryRadius = radius;
    glCheck("boundary upload");
}

void Renderer::setWalls(const std::vector<BoundaryTriangles>& walls) {
    std::vector<WallVertex> vertices;
    std::vector<uint32_t> indices;
    m_walls.assign(walls.size(), Wall{});
    m_wallBounds.assign(walls.size(), {Vec3{kHuge, kHuge, kHuge}, Vec3{-kHuge, -kHuge, -kHuge}});
    for (size_t b = 0; b < walls.size(); ++b) {
        const BoundaryTriangles& t = walls[b];
        const uint32_t base = static_cast<uint32_t>(vertices.size());
        for (size_t i = 0; i < t.positions.size(); ++i) {
            const Vec3 p = t.positions[i], n = i < t.normals.size() ? t.normals[i] : Vec3{};
            const Vec4 c = i < t.colors.size() ? t.colors[i] : Vec4{};
            vertices.push_back(WallVertex{{p.x, p.y, p.z}, {n.x, n.y, n.z}, {c.x, c.y, c.z, c.w}});
            m_wallBounds[b].first = vmin(m_wallBounds[b].first, p);
            m_wallBounds[b].second = vmax(m_wallBounds[b].second, p);
        }
        m_walls[b].firstIndex = static_cast<int>(indices.size());
        m_walls[b].count = static_cast<int>(t.indices.size());
        m_walls[b].fluidInside = t.fluidInside;
        m_walls[b].twoSided = t.twoSided;
        for (uint32_t i : t.indices) indices.push_back(base + i);  // one buffer: offsets baked in
    }
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, m_wallVbo);
    glBufferData(GL_ARRAY_BUFFER, vertices.size() * sizeof(WallVertex), vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m_wallEbo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, indices.size() * sizeof(uint32_t), indices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    m_wallPoses.assign(walls.size(), Mat4::identity());
    glCheck("wall upload");
}

void Renderer::setWallPoses(const std::vector<RigidMotion>& poses) {
    for (size_t b = 0; b < poses.size() && b < m_wallPoses.size(); ++b) m_wallPoses[b] = poseMatrix(poses[b]);
}

void Renderer::ensureFluidCapacity(int count) {
    if (count <= m_fluidCapacity) return;
    // Whole blocks of 64, so that the densities start on a shader storage buffer offset's
    // alignment (1024 bytes; GL guarantees at most 256): the splats bind them as their own block.
    const int n = (count + 63) / 64 * 64;
    m_interop.reset();
    m_interopTried = false;
    // One buffer (one interop mapping): n packed particles, then their n relative densities.
    glBindBuffer(GL_ARRAY_BUFFER, m_fluidVbo);
    glBufferData(GL_ARRAY_BUFFER, size_t(n) * (sizeof(Vec4) + sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
    for (unsigned vao : {m_fluidVao, m_fluidPointVao}) {
        glBindVertexArray(vao);
        glEnableVertexAttribArray(2);
        glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, sizeof(float),
                              reinterpret_cast<void*>(size_t(n) * sizeof(Vec4)));
    }
    glBindVertexArray(0);
    m_fluidCapacity = n;
    m_bulkDensities = 0;  // a new buffer holds nothing yet
    glCheck("fluid buffer allocation");
}

// [SECTION] per frame -------------------------------------------------------------------------

void Renderer::setFluid(Backend backend, const FluidView& fluid, ColorField field,
                        float restDensity, float radius) {
    ensureFluidCapacity(fluid.n);
    m_bulkDensities = 0;  // this pack writes the fluid's own
    m_fluidCount = fluid.n;
    m_fluidRadius = radius;
    m_timings = FrameTimings{};
#if defined(ORILLA_WITH_CUDA)
    if (backend == Backend::Cuda && !m_interopTried) {
        m_interopTried = true;
        try {
            m_interop = std::make_unique<Interop>(m_fluidVbo);
            m_interopActive = true;
        } catch (const Error& e) {
            m_interopActive = false;
            m_interopNote = e.what();
        }
    }
    if (backend == Backend::Cuda && m_interopActive) {
        glFinish();  // GL is done with last frame's vertices before CUDA writes them
        CudaGlBuffer::synchronize();
        double t = nowMs();
        Vec4* dst = static_cast<Vec4*>(m_interop->buffer.map());
        m_timings.mapMs = nowMs() - t;
        t = nowMs();
        packFluid(backend, fluid, field, restDensity, dst, reinterpret_cast<float*>(dst + m_fluidCapacity));
        CudaGlBuffer::synchronize();
        m_timings.packMs = nowMs() - t;
        t = nowMs();
        m_interop->buffer.unmap();
        m_timings.unmapMs = nowMs() - t;
        return;
    }
#endif
    double t = nowMs();
    if (backend == Backend::Cpu) {
        m_host.resize(fluid.n);
        m_hostDensity.resize(fluid.n);
        packFluid(backend, fluid, field, restDensity, m_host.data(), m_hostDensity.data());
    } else {
        // CUDA simulation, GL on another device (e.g. llvmpipe): pack on the device, copy to host.
        Buffer<Vec4> staging(backend, fluid.n);
        Buffer<float> density(backend, fluid.n);
        packFluid(backend, fluid, field, restDensity, staging.data(), density.data());
        m_host = staging.download();
        m_hostDensity = density.download();
    }
    m_timings.packMs = nowMs() - t;
    t = nowMs();
    uploadFluid(m_host.data(), m_hostDensity.data(), fluid.n);
    m_timings.uploadMs = nowMs() - t;
}

void Renderer::uploadFluid(const Vec4* packed, const float* relativeDensity, int n) {
    glBindBuffer(GL_ARRAY_BUFFER, m_fluidVbo);
    if (n == 0) return;
    glBufferSubData(GL_ARRAY_BUFFER, 0, size_t(n) * sizeof(Vec4), packed);
    if (relativeDensity)
        glBufferSubData(GL_ARRAY_BUFFER, size_t(m_fluidCapacity) * sizeof(Vec4), size_t(n) * sizeof(float),
                        relativeDensity);
}

void Renderer::setPackedFluid(const std::vector<Vec4>& packed, float radius) {
    const int n = static_cast<int>(packed.size());
    ensureFluidCapacity(n);
    m_fluidCount = n;
    m_fluidRadius = radius;
    m_timings = FrameTimings{};
    const double t = nowMs();
    // The bulk densities once: only setFluid writes others (m_bulkDensities says how many are in).
    const bool fill = m_bulkDensities < n;
    if (fill) {
        m_hostDensity.assign(size_t(n), kBulkDensity);
        m_bulkDensities = n;
    }
    uploadFluid(packed.data(), fill ? m_hostDensity.data() : nullptr, n);
    m_timings.uploadMs = nowMs() - t;
}

void Renderer::setParticleBounds(Vec3 lo, Vec3 hi) {
    m_haveBounds = true;
    m_boundsLo = lo, m_boundsHi = hi;
}

// A sprite's side is at most the tangent quad's projection, 2 f r / sqrt(D^2 - r^2) at the
// distance D of the bounds' nearest point, stretched by at most 1 / cos^2 of the frame corner's
// angle off the axis, plus the rim pixel. Points are also clipped by their centre and depth: the
// bounds must lie well beyond the near plane (20 radii and the plane), so no sphere crosses it,
// and inside the frame, so no sphere whose centre is outside shows a part of itself.
float Renderer::largestSpriteSide(const Camera& camera) const {
    constexpr float none = std::numeric_limits<float>::infinity();
    if (!m_haveBounds) return none;
    const float r = std::max(m_fluidRadius, m_boundaryRadius);
    Vec3 lo = m_boundsLo, hi = m_boundsHi;
    if (m_boundaryCount > 0) lo = vmin(lo, m_samplesLo), hi = vmax(hi, m_samplesHi);
    const Mat4 toClip = camera.projection() * camera.view();
    for (int c = 0; c < 8; ++c) {
        const Vec4 q = toClip * toVec4(makeVec3(c & 1 ? hi.x + r : lo.x - r, c & 2 ? hi.y + r : lo.y - r,
                                                c & 4 ? hi.z + r : lo.z - r), 1.f);
        if (!(q.w > 0.f && std::fabs(q.x) <= q.w && std::fabs(q.y) <= q.w)) return none;
    }
    const Vec3 nearest = vmin(vmax(camera.eye, lo), hi);
    const float D = length(camera.eye - nearest) - r;  // to the nearest sphere surface
    if (!(D > 20.f * r + camera.zNear)) return none;
    const float t = std::tan(0.5f * camera.fovY);
    const float corner2 = t * t * (1.f + camera.aspect * camera.aspect);  // tan^2 of the corner's angle
    const float focal = 0.5f * float(m_height) / t;
    return 2.f * focal * r / std::sqrt(D * D - r * r) * (1.f + corner2) + 2.f;
}

const char* impostorsName(Impostors kind) {
    return kind == Impostors::Splats ? "splats" : kind == Impostors::Sprites ? "sprites" : "quads";
}

// Splats need the particles and the frame within what one shader storage block may hold.
Impostors Renderer::impostors(const Camera& camera, const FrameStyle& style) const {
    if (!style.pointSprites) return Impostors::Quads;
    const float side = largestSpriteSide(camera);
    if (style.computeSplats && side <= kMaxSplatSide && fluidFitsStorageBlock() &&
        GLint64(m_width) * m_height * 2 * GLint64(sizeof(uint32_t)) <= m_maxStorageBlock)  // the thickness's
        return Impostors::Splats;
    return side <= m_maxPointSize ? Impostors::Sprites : Impostors::Quads;
}

void Renderer::bindFramebuffer() {
    glBindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    glViewport(0, 0, m_width, m_height);
}

Renderer::Target Renderer::makeTarget(unsigned colorFormat, bool depth) {
    Target t;
    glGenTextures(1, &t.color);
    glBindTexture(GL_TEXTURE_2D, t.color);
    glTexStorage2D(GL_TEXTURE_2D, 1, colorFormat, m_width, m_height);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (depth) {
        glGenTextures(1, &t.depth);
        glBindTexture(GL_TEXTURE_2D, t.depth);
        glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, m_width, m_height);
    }
    glGenFramebuffers(1, &t.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.color, 0);
    if (depth) glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, t.depth, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw Error("OpenGL: a surface-mode framebuffer is incomplete");
    return t;
}

// The colour scalar at 0 and 1 of the map (an empty range widened to 1).
struct ColorRange {
    float lo, hi;
};
static ColorRange colorRange(const FrameStyle& style) {
    return {style.rangeMin, style.rangeMax > style.rangeMin ? style.rangeMax : style.rangeMin + 1.f};
}

// What both sphere shaders (impostor.vert/.frag and splat_resolve.frag) read from the frame:
// camera, frame size, colour map and range, light, shadows, and which output they write.
void Renderer::setSphereUniforms(const ShaderProgram& p, const Camera& camera, const FrameStyle& style,
                                 int output) const {
    const Mat4 view = camera.view(), proj = camera.projection();
    const ColorRange range = colorRange(style);
    setColormap(p);
    glUniformMatrix4fv(p.uniform("uView"), 1, GL_FALSE, view.m.data());
    glUniformMatrix4fv(p.uniform("uProj"), 1, GL_FALSE, proj.m.data());
    glUniform2f(p.uniform("uRange"), range.lo, range.hi);
    glUniform2f(p.uniform("uViewport"), float(m_width), float(m_height));
    glUniform1f(p.uniform("uAmbient"), 0.3f);
    glUniform1i(p.uniform("uOutput"), output);
    setLight(p, camera, style);
    setShadows(p, camera);
}

// The fluid's packed particles as shader storage block 0, their densities as block 1.
void Renderer::bindFluidStorage() const {
    glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 0, m_fluidVbo, 0, GLsizeiptr(m_fluidCapacity) * sizeof(Vec4));
    glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 1, m_fluidVbo, GLintptr(m_fluidCapacity) * sizeof(Vec4),
                      GLsizeiptr(m_fluidCapacity) * sizeof(float));
}
// The bound compute program over the fluid: groups of 128 threads, at most 65535 of them (the
// shaders loop over the rest), its writes visible to what follows.
void Renderer::dispatchOverFluid() const {
    glDispatchCompute(GLuint(std::min<int64_t>((int64_t(m_fluidCount) + 127) / 128, 65535)), 1, 1);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}
bool Renderer::fluidFitsStorageBlock() const {
    return GLint64(m_fluidCapacity) * GLint64(sizeof(Vec4)) <= m_maxStorageBlock;
}

// output: 0 shaded colour, 1 eye depth, 2 thickness (impostor.frag's uOutput); spray: which fluid
// particles (impostor.vert's uSpray).
void Renderer::drawParticles(const Camera& camera, const FrameStyle& style, int output, bool boundary,
                             int spray) {
    const ShaderProgram& p = *m_impostor;
    glUseProgram(p.id());
    setSphereUniforms(p, camera, style, output);
    glUniform3f(p.uniform("uEye"), camera.eye.x, camera.eye.y, camera.eye.z);
    const Impostors kind = impostors(camera, style);
    const bool points = kind != Impostors::Quads;
    glUniform1i(p.uniform("uPoints"), points ? 1 : 0);
    auto drawImpostors = [points](unsigned quadVao, unsigned pointVao, int count) {
        glBindVertexArray(points ? pointVao : quadVao);
        if (points)
            glDrawArrays(GL_POINTS, 0, count);
        else
            glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count);
    };
    if (!boundary && m_fluidCount > 0) {
        if (spray != 2) m_timings.impostors = kind;
        // Spray (2): the droplets, white and smaller, shaded like the spheres.
        const float radius = spray == 2 ? 0.7f * m_fluidRadius : m_fluidRadius;
        const bool uniformColor = spray == 2 || style.uniformFluid;
        const Vec3 color = spray == 2 ? makeVec3(0.92f, 0.95f, 0.97f) : makeVec3(0.25f, 0.45f, 0.85f);
        if (style.sprayBelow <= 0.f) spray = 0;
        if (kind == Impostors::Splats) {
            drawSplats(camera, style, output, spray, radius, uniformColor, color);
            glUseProgram(p.id());  // for the boundary samples below
        } else {
            glUniform1f(p.uniform("uRadius"), radius);
            glUniform1i(p.uniform("uUniformColor"), uniformColor ? 1 : 0);
            glUniform3f(p.uniform("uColor"), color.x, color.y, color.z);
            glUniform1i(p.uniform("uSpray"), spray);
            glUniform1f(p.uniform("uSprayBelow"), style.sprayBelow);
            glVertexAttrib4f(1, 0.f, 0.f, 0.f, 0.f);  // no normal: never culled
            drawImpostors(m_fluidVao, m_fluidPointVao, m_fluidCount);
        }
    }
    // The boundaries drawn as samples (the others are walls or hidden).
    GLuint mask[8];
    bool anySamples = false;
    for (int b = 0; b < 256; ++b) {
        const bool on = lookOf(style, size_t(b)).draw == BoundaryDraw::Samples;
        if (b % 32 == 0) mask[b / 32] = 0;
        mask[b / 32] |= GLuint(on) << (b % 32);
        anySamples = anySamples || (on && b < m_boundaryIds);
    }
    if (boundary && m_boundaryCount > 0 && anySamples) {
        glUniform1uiv(p.uniform("uSampleMask"), 8, mask);
        glUniform1i(p.uniform("uSpray"), 0);
        glUniform1f(p.uniform("uRadius"), m_boundaryRadius);
        glUniform1i(p.uniform("uUniformColor"), 1);
        glUniform3f(p.uniform("uColor"), kBoundaryGrey[0], kBoundaryGrey[1], kBoundaryGrey[2]);
        drawImpostors(m_boundaryVao, m_boundaryPointVao, m_boundaryCount);
    }
    glBindVertexArray(0);
}

// Compute splats (docs/rendering.md, "Compute splats"): splat.comp finds per pixel the nearest
// sphere (two passes) or sums the chords, splat_resolve.frag draws the result into the bound
// framebuffer as impostor.frag would, depth-tested like the sprites. The GL's rasteriser is not
// used: on an H100 only a few of the SMs run graphics shaders, while compute runs on all of them.
void Renderer::drawSplats(const Camera& camera, const FrameStyle& style, int output, int spray, float radius,
                          bool uniformColor, Vec3 color) {
    const size_t pixels = size_t(m_width) * size_t(m_height);
    if (!m_splat) {
        m_splat = std::make_unique<ShaderProgram>("splat.comp");
        m_splatResolve = std::make_unique<ShaderProgram>("fullscreen.vert", "splat_resolve.frag");
        glGenBuffers(3, m_splatBuffers);
        const size_t bytes[3] = {pixels * 4, pixels * 4, pixels * 8};
        for (int b = 0; b < 3; ++b) {
            glBindBuffer(GL_SHADER_STORAGE_BUFFER, m_splatBuffers[b]);
            glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(bytes[b]), nullptr, GL_DYNAMIC_COPY);
        }
        if (!m_emptyVao) glGenVertexArrays(1, &m_emptyVao);
    }
    const Mat4 view = camera.view(), proj = camera.projection();
    const float unit = 2.f * radius / 4096.f;  // a chord in 1/4096 of the diameter
    const ColorRange range = colorRange(style);
    bindFluidStorage();
    for (int b = 0; b < 3; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2 + b, m_splatBuffers[b]);
    const GLuint none = 0xffffffffu, zero = 0;
    const bool thickness = output == 2;
    for (int b = 0; b < 3; ++b) {
        if (thickness != (b == 2)) continue;
        glBindBuffer(GL_SHADER_STORAGE_BUFFER, m_splatBuffers[b]);
        glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT,
                          b == 2 ? &zero : &none);
    }
    const ShaderProgram& s = *m_splat;
    glUseProgram(s.id());
    glUniformMatrix4fv(s.uniform("uView"), 1, GL_FALSE, view.m.data());
    glUniformMatrix4fv(s.uniform("uProj"), 1, GL_FALSE, proj.m.data());
    glUniform1f(s.uniform("uRadius"), radius);
    glUniform2f(s.uniform("uViewport"), float(m_width), float(m_height));
    glUniform2f(s.uniform("uRange"), range.lo, range.hi);
    glUniform1ui(s.uniform("uCount"), GLuint(m_fluidCount));
    glUniform1i(s.uniform("uSpray"), spray);
    glUniform1f(s.uniform("uSprayBelow"), style.sprayBelow);
    glUniform1f(s.uniform("uThicknessUnit"), unit);
    // Thickness: pass 2 alone; else the nearest depth (0), then the winner at it (1).
    for (int pass = thickness ? 2 : 0; pass <= (thickness ? 2 : 1); ++pass) {
        glUniform1i(s.uniform("uPass"), pass);
        dispatchOverFluid();
    }
    const ShaderProgram& r = *m_splatResolve;
    glUseProgram(r.id());
    setSphereUniforms(r, camera, style, output);
    glUniform1f(r.uniform("uRadius"), radius);
    glUniform1i(r.uniform("uUniformColor"), uniformColor ? 1 : 0);
    glUniform3f(r.uniform("uColor"), color.x, color.y, color.z);
    glUniform1f(r.uniform("uThicknessUnit"), unit);
    GLboolean blend = GL_FALSE;
    glGetBooleanv(GL_BLEND, &blend);
    glDisable(GL_BLEND);  // the thickness is summed already
    glBindVertexArray(m_emptyVao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    if (blend) glEnable(GL_BLEND);
}

// The shadow map's fluid casters as compute splats (shadow_splat.comp): per texel the nearest
// depth, then a full-screen pass over the bound shadow framebuffer writes it, depth-tested
// against the walls.
void Renderer::drawShadowSplats(const Mat4& lightView, const Mat4& lightProj) {
    if (!m_shadowSplat) {
        m_shadowSplat = std::make_unique<ShaderProgram>("shadow_splat.comp");
        m_shadowSplatResolve =
            std::make_unique<ShaderProgram>("fullscreen.vert", "shadow_splat_resolve.frag");
        glGenBuffers(1, &m_shadowSplatBuffer);
        glBindBuffer(GL_SHADER_STORAGE_BUFFER, m_shadowSplatBuffer);
        glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(kShadowMapSize) * kShadowMapSize * sizeof(uint32_t),
                     nullptr, GL_DYNAMIC_COPY);
        if (!m_emptyVao) glGenVertexArrays(1, &m_emptyVao);
    }
    const GLuint none = 0xffffffffu;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, m_shadowSplatBuffer);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
    bindFluidStorage();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, m_shadowSplatBuffer);
    const ShaderProgram& s = *m_shadowSplat;
    glUseProgram(s.id());
    glUniformMatrix4fv(s.uniform("uLightView"), 1, GL_FALSE, lightView.m.data());
    glUniformMatrix4fv(s.uniform("uLightProj"), 1, GL_FALSE, lightProj.m.data());
    glUniform1f(s.uniform("uRadius"), m_fluidRadius);
    glUniform1i(s.uniform("uSize"), kShadowMapSize);
    glUniform1ui(s.uniform("uCount"), GLuint(m_fluidCount));
    dispatchOverFluid();
    const ShaderProgram& r = *m_shadowSplatResolve;
    glUseProgram(r.id());
    glUniform1i(r.uniform("uSize"), kShadowMapSize);
    glBindVertexArray(m_emptyVao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

// The key light in view space: the scene's world direction turned by the view, or the headlight.
void Renderer::setLight(const ShaderProgram& p, const Camera& camera, const FrameStyle& style) const {
    Vec3 l = makeVec3(-0.4f, 0.6f, 1.f);
    if (style.lightDirection && length2(*style.lightDirection) > 0.f)
        l = xyz(camera.view() * toVec4(*style.lightDirection, 0.f));
    l = l / length(l);
    glUniform3f(p.uniform("uLight"), l.x, l.y, l.z);
}

// The shadow map of a world key light: an orthographic view along the light over the opaque
// walls' world bounds (and a margin towards the light for fluid above them), into which the walls
// the camera draws and the fluid spheres write their depth. False (no shadows) for the headlight
// or without opaque walls.
bool Renderer::renderShadowMap(const Camera& camera, const FrameStyle& style) {
    m_shadowsOn = false;
    if (!style.shadows || !style.lightDirection || length2(*style.lightDirection) == 0.f) return false;
    const Vec3 l = *style.lightDirection / length(*style.lightDirection);
    const Vec3 helper = std::fabs(l.z) < 0.99f ? makeVec3(0.f, 0.f, 1.f) : makeVec3(0.f, 1.f, 0.f);
    const Vec3 s = cross(helper, l) / length(cross(helper, l)), u = cross(l, s);
    // Light space: x = s, y = u, z = l (towards the light, as a camera's z points to its eye).
    Mat4 v = Mat4::identity();
    for (int c = 0; c < 3; ++c) {
        v.at(0, c) = component(s, c);
        v.at(1, c) = component(u, c);
        v.at(2, c) = component(l, c);
    }
    Vec3 lo{kHuge, kHuge, kHuge}, hi{-kHuge, -kHuge, -kHuge};
    for (size_t b = 0; b < m_walls.size(); ++b) {
        if (m_walls[b].count == 0 || lookOf(style, b).draw != BoundaryDraw::Triangles) continue;
        const auto& [blo, bhi] = m_wallBounds[b];
        for (int k = 0; k < 8; ++k) {
            const Vec3 corner{k & 1 ? bhi.x : blo.x, k & 2 ? bhi.y : blo.y, k & 4 ? bhi.z : blo.z};
            const Vec3 p = xyz(v * (m_wallPoses[b] * toVec4(corner, 1.f)));
            lo = vmin(lo, p);
            hi = vmax(hi, p);
        }
    }
    if (!(lo.x < hi.x)) return false;
    const Vec3 extent = hi - lo;
    const float pad = 0.02f * std::max(extent.x, extent.y) + 1e-4f;
    lo = lo - makeVec3(pad, pad, pad);
    hi = hi + makeVec3(pad, pad, 0.5f * std::max({extent.x, extent.y, extent.z}));  // fluid above the walls
    Mat4 p = Mat4::identity();  // glOrtho(lo.x, hi.x, lo.y, hi.y, near = -hi.z, far = -lo.z)
    p.at(0, 0) = 2.f / (hi.x - lo.x);
    p.at(1, 1) = 2.f / (hi.y - lo.y);
    p.at(2, 2) = -2.f / (hi.z - lo.z);
    p.at(0, 3) = -(hi.x + lo.x) / (hi.x - lo.x);
    p.at(1, 3) = -(hi.y + lo.y) / (hi.y - lo.y);
    p.at(2, 3) = -(hi.z + lo.z) / (hi.z - lo.z);
    m_lightView = v;
    m_lightProj = p;
    m_shadowOffset = 2.f * std::max(hi.x - lo.x, hi.y - lo.y) / kShadowMapSize;  // two texels

    if (!m_shadowFbo) {
        glGenTextures(1, &m_shadowTex);
        glBindTexture(GL_TEXTURE_2D, m_shadowTex);
        glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, kShadowMapSize, kShadowMapSize);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
        glGenFramebuffers(1, &m_shadowFbo);
        glBindFramebuffer(GL_FRAMEBUFFER, m_shadowFbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, m_shadowTex, 0);
        glDrawBuffer(GL_NONE);
        glReadBuffer(GL_NONE);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            throw Error("OpenGL: the shadow-map framebuffer is incomplete");
        m_shadowSphere = std::make_unique<ShaderProgram>("shadow_sphere.vert", "shadow_sphere.frag");
        m_shadowWall = std::make_unique<ShaderProgram>("shadow_wall.vert", "shadow_wall.frag");
    }
    glBindFramebuffer(GL_FRAMEBUFFER, m_shadowFbo);
    glViewport(0, 0, kShadowMapSize, kShadowMapSize);
    glDepthMask(GL_TRUE);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    const Mat4 lightViewProj = p * v;
    const ShaderProgram& w = *m_shadowWall;
    glUseProgram(w.id());
    glUniformMatrix4fv(w.uniform("uLightViewProj"), 1, GL_FALSE, lightViewProj.m.data());
    glUniform3f(w.uniform("uEye"), camera.eye.x, camera.eye.y, camera.eye.z);
    glBindVertexArray(m_wallVao);
    for (size_t b = 0; b < m_walls.size(); ++b) {
        const Wall& wall = m_walls[b];
        if (wall.count == 0 || lookOf(style, b).draw != BoundaryDraw::Triangles) continue;
        // The camera's rule: the fluid side of a container is the back of its (outward) triangles.
        glUniform1f(w.uniform("uFluidSide"), wall.twoSided ? 0.f : wall.fluidInside ? -1.f : 1.f);
        glUniformMatrix4fv(w.uniform("uModel"), 1, GL_FALSE, m_wallPoses[b].m.data());
        glDrawElements(GL_TRIANGLES, wall.count, GL_UNSIGNED_INT,
                       reinterpret_cast<void*>(size_t(wall.firstIndex) * sizeof(uint32_t)));
    }
    // The fluid casters: compute splats where a caster spans at most kMaxSplatSide texels (as
    // the camera's splats, the same texels as the quads), else a quad each.
    const float casterSide =
        2.f * m_fluidRadius * std::max(p.at(0, 0), p.at(1, 1)) * 0.5f * kShadowMapSize + 2.f;
    if (m_fluidCount > 0 && style.computeSplats && casterSide <= kMaxSplatSide && fluidFitsStorageBlock()) {
        drawShadowSplats(v, p);
    } else if (m_fluidCount > 0) {
        const ShaderProgram& f = *m_shadowSphere;
        glUseProgram(f.id());
        glUniformMatrix4fv(f.uniform("uLightView"), 1, GL_FALSE, v.m.data());
        glUniformMatrix4fv(f.uniform("uLightProj"), 1, GL_FALSE, p.m.data());
        glUniform1f(f.uniform("uRadius"), m_fluidRadius);
        glBindVertexArray(m_fluidVao);
        glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, m_fluidCount);
    }
    glBindVertexArray(0);
    m_shadowsOn = true;
    glCheck("shadow map");
    return true;
}

// render.environment as a texture: linear, wrapping around in azimuth, clamped at the poles.
void Renderer::setEnvironment(const std::string& path) {
    if (path.empty() || path == m_environmentPath) return;
    Image image;
    try {
        image = readPng(path);
    } catch (const Error& e) {
        throw Error(std::string("render.environment: ") + e.what());
    }
    if (!m_environmentTex) glGenTextures(1, &m_environmentTex);
    glBindTexture(GL_TEXTURE_2D, m_environmentTex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 image.rgba.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindTexture(GL_TEXTURE_2D, 0);
    m_environmentPath = path;
}

// The shadow map for a program that lights with shadowAt (shaders/common.glsl), on texture unit 3.
void Renderer::setShadows(const ShaderProgram& p, const Camera& camera) const {
    glUniform1i(p.uniform("uShadows"), m_shadowsOn ? 1 : 0);
    if (!m_shadowsOn) return;
    Mat4 bias = Mat4::identity();  // [-1, 1] -> [0, 1]
    for (int i = 0; i < 3; ++i) bias.at(i, i) = 0.5f, bias.at(i, 3) = 0.5f;
    const Mat4 toShadow = bias * m_lightProj * m_lightView * rigidInverse(camera.view());
    glUniformMatrix4fv(p.uniform("uViewToShadow"), 1, GL_FALSE, toShadow.m.data());
    glUniform1f(p.uniform("uShadowOffset"), m_shadowOffset);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, m_shadowTex);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(p.uniform("uShadowMap"), 3);
}

// Opaque walls (glass = false): only the side of each wall that the fluid sees, where it faces the
// eye (a container's back faces, an obstacle's front faces; both sides of an open sheet and of a
// 2-D wall), so a closed tank's near walls never hide the fluid. Glass: every wall of the glass
// boundaries blended over what is drawn, without writing depth, the far sides (back faces) first
// and then the near sides, which for a convex tank or body is back to front.
void Renderer::drawWalls(const Camera& camera, const FrameStyle& style, bool glass) {
    bool any = false;
    for (size_t b = 0; b < m_walls.size(); ++b)
        any = any || (m_walls[b].count > 0 &&
                      lookOf(style, b).draw == (glass ? BoundaryDraw::Glass : BoundaryDraw::Triangles));
    if (!any) return;
    const Mat4 view = camera.view(), proj = camera.projection();
    const ShaderProgram& p = *m_wall;
    glUseProgram(p.id());
    glUniformMatrix4fv(p.uniform("uView"), 1, GL_FALSE, view.m.data());
    glUniformMatrix4fv(p.uniform("uProj"), 1, GL_FALSE, proj.m.data());
    glUniform1f(p.uniform("uAmbient"), 0.35f);
    glUniform1i(p.uniform("uGlass"), glass ? 1 : 0);
    glUniform1f(p.uniform("uOpacity"), style.glassOpacity);
    setLight(p, camera, style);
    setShadows(p, camera);
    glBindVertexArray(m_wallVao);
    glEnable(GL_DEPTH_TEST);
    if (glass) {
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
    }
    for (int pass = 0; pass < (glass ? 2 : 1); ++pass)
        for (size_t b = 0; b < m_walls.size(); ++b) {
            const Wall& w = m_walls[b];
            const BoundaryLook look = lookOf(style, b);
            if (w.count == 0 || look.draw != (glass ? BoundaryDraw::Glass : BoundaryDraw::Triangles))
                continue;
            if (w.twoSided) {
                if (pass == 1) continue;  // both sides at once
                glDisable(GL_CULL_FACE);
            } else {
                glEnable(GL_CULL_FACE);
                glCullFace(glass ? (pass == 0 ? GL_FRONT : GL_BACK) : (w.fluidInside ? GL_FRONT : GL_BACK));
            }
            glUniformMatrix4fv(p.uniform("uModel"), 1, GL_FALSE, m_wallPoses[b].m.data());
            glUniform3f(p.uniform("uColor"), look.color.x, look.color.y, look.color.z);
            glUniform1i(p.uniform("uOwnColor"), look.ownColor ? 1 : 0);
            glDrawElements(GL_TRIANGLES, w.count, GL_UNSIGNED_INT,
                           reinterpret_cast<void*>(size_t(w.firstIndex) * sizeof(uint32_t)));
        }
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    glBindVertexArray(0);
}

void Renderer::markPass(const char* name) {
    if (m_passMarks == kPassMarks) return;
    glQueryCounter(m_passQueries[m_passMarks], GL_TIMESTAMP);
    m_passNames[m_passMarks++] = name;
}

// Waits for the frame's last pass (the read-back would).
void Renderer::readPassTimes() {
    m_timings.passMs.clear();
    GLuint64 previous = 0;
    for (int k = 0; k < m_passMarks; ++k) {
        GLuint64 ns = 0;
        glGetQueryObjectui64v(m_passQueries[k], GL_QUERY_RESULT, &ns);
        if (k > 0) m_timings.passMs.emplace_back(m_passNames[k], double(ns - previous) * 1e-6);
        previous = ns;
    }
    m_passMarks = 0;
    GLuint64 ns = 0;
    glGetQueryObjectui64v(m_query, GL_QUERY_RESULT, &ns);
    m_timings.impostorMs = ns * 1e-6;
}

void Renderer::draw(const Camera& camera, const FrameStyle& style) {
    m_passMarks = 0;
    markPass("start");
    if (renderShadowMap(camera, style)) markPass("shadow");
    if (style.surface) {
        drawSurface(camera, style);
        readPassTimes();
        glCheck("Renderer::drawSurface");
        return;
    }
    bindFramebuffer();
    glClearColor(style.background.x, style.background.y, style.background.z, 1.f);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glBeginQuery(GL_TIME_ELAPSED, m_query);
    drawParticles(camera, style, 0, false);
    glEndQuery(GL_TIME_ELAPSED);
    markPass("fluid");
    drawParticles(camera, style, 0, true);
    drawWalls(camera, style, false);
    drawWalls(camera, style, true);  // after everything opaque
    markPass("boundaries");
    drawScreen(camera, style);
    markPass("overlay");
    readPassTimes();
    glCheck("Renderer::draw");
}

// Screen-space fluid surface [van der Laan et al. 2009; Green 2010]: the fluid's eye depth and
// thickness from the impostors, the depth smoothed by a bilateral filter, then shaded as a
// refracting, absorbing, reflecting surface over the scene drawn without the fluid.
void Renderer::drawSurface(const Camera& camera, const FrameStyle& style) {
    if (!m_scene.fbo) {
        m_scene = makeTarget(GL_RGBA8, true);
        m_fluidDepth = makeTarget(GL_R32F, true);
        m_thickness = makeTarget(GL_RG16F, false);  // chords, chords x field
        m_smoothed[0] = makeTarget(GL_R32F, false);
        m_smoothed[1] = makeTarget(GL_R32F, false);
        m_smooth = std::make_unique<ShaderProgram>("fullscreen.vert", "surface_smooth.frag");
        m_composite = std::make_unique<ShaderProgram>("fullscreen.vert", "surface_composite.frag");
        glGenVertexArrays(1, &m_emptyVao);
    }
    glViewport(0, 0, m_width, m_height);
    glDisable(GL_CULL_FACE);
    glDepthMask(GL_TRUE);
    // 1. The scene without the fluid.
    glBindFramebuffer(GL_FRAMEBUFFER, m_scene.fbo);
    glClearColor(style.background.x, style.background.y, style.background.z, 1.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    drawParticles(camera, style, 0, true);
    drawWalls(camera, style, false);  // the tank the surface refracts
    markPass("scene");
    // 2. Fluid eye depth (nearest sphere surface per pixel), 0 where there is none.
    glBindFramebuffer(GL_FRAMEBUFFER, m_fluidDepth.fbo);
    glClearColor(0.f, 0.f, 0.f, 0.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glBeginQuery(GL_TIME_ELAPSED, m_query);
    drawParticles(camera, style, 1, false, 1);  // spray is drawn as droplets in 6.
    glEndQuery(GL_TIME_ELAPSED);
    markPass("fluid_depth");
    // 3. Thickness: chord lengths summed over all spheres (and the chord-weighted field).
    glBindFramebuffer(GL_FRAMEBUFFER, m_thickness.fbo);
    glClear(GL_COLOR_BUFFER_BIT);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    drawParticles(camera, style, 2, false, 1);
    glDisable(GL_BLEND);
    markPass("thickness");
    // 4. Bilateral smoothing, three times horizontal + vertical; the kernel spans about three particle
    //    radii on screen at the camera's target distance.
    const float focal = 0.5f * m_height / std::tan(0.5f * camera.fovY);
    const float distance = length(camera.target - camera.eye);
    const int radius = std::clamp(int(std::lround(3.f * focal * m_fluidRadius / distance)), 1, 32);
    glUseProgram(m_smooth->id());
    glUniform1i(m_smooth->uniform("uDepth"), 0);
    glUniform1i(m_smooth->uniform("uRadius"), radius);
    glUniform1f(m_smooth->uniform("uDepthFalloff"), 1.f / (2.f * m_fluidRadius));
    glBindVertexArray(m_emptyVao);
    glActiveTexture(GL_TEXTURE0);
    unsigned source = m_fluidDepth.color;
    for (int pass = 0; pass < 6; ++pass) {
        const Target& dst = m_smoothed[pass % 2];
        glBindFramebuffer(GL_FRAMEBUFFER, dst.fbo);
        glBindTexture(GL_TEXTURE_2D, source);
        glUniform2i(m_smooth->uniform("uDirection"), pass % 2 == 0 ? 1 : 0, pass % 2 == 0 ? 0 : 1);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        source = dst.color;
    }
    markPass("smoothing");
    // 5. The scene into the output, then the surface over it (depth-tested against the walls).
    glBindFramebuffer(GL_READ_FRAMEBUFFER, m_scene.fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, m_fbo);
    glBlitFramebuffer(0, 0, m_width, m_height, 0, 0, m_width, m_height,
                      GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    bindFramebuffer();
    glEnable(GL_DEPTH_TEST);
    const ShaderProgram& c = *m_composite;
    glUseProgram(c.id());
    const Mat4 proj = camera.projection();
    glUniformMatrix4fv(c.uniform("uProj"), 1, GL_FALSE, proj.m.data());
    glUniform3f(c.uniform("uAbsorption"), style.absorption.x, style.absorption.y, style.absorption.z);
    glUniform3f(c.uniform("uWaterColor"), style.waterColor.x, style.waterColor.y, style.waterColor.z);
    glUniform1i(c.uniform("uField"), style.surfaceField && !style.uniformFluid ? 1 : 0);
    {
        // The view's rotation is orthonormal: its inverse is its transpose (column-major: the
        // 3x3 of view.m read row by row).
        const Mat4 view = camera.view();
        float toWorld[9];
        for (int col = 0; col < 3; ++col)
            for (int row = 0; row < 3; ++row) toWorld[col * 3 + row] = view.at(col, row);
        glUniformMatrix3fv(c.uniform("uViewToWorld"), 1, GL_FALSE, toWorld);
        glUniform3f(c.uniform("uBackground"), style.background.x, style.background.y, style.background.z);
    }
    const bool environment = !style.environment.empty();
    glUniform1i(c.uniform("uEnvironmentOn"), environment ? 1 : 0);
    if (environment) {
        setEnvironment(style.environment);  // decoded once per path
        glActiveTexture(GL_TEXTURE4);
        glBindTexture(GL_TEXTURE_2D, m_environmentTex);
        glActiveTexture(GL_TEXTURE0);
        glUniform1i(c.uniform("uEnvironment"), 4);
    }
    setColormap(c);
    glUniform1f(c.uniform("uRefraction"), 0.08f);
    setLight(c, camera, style);
    const unsigned textures[3] = {source, m_thickness.color, m_scene.color};
    const char* names[3] = {"uDepth", "uThickness", "uScene"};
    for (int i = 0; i < 3; ++i) {
        glActiveTexture(GL_TEXTURE0 + i);
        glBindTexture(GL_TEXTURE_2D, textures[i]);
        glUniform1i(c.uniform(names[i]), i);
    }
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(0);
    markPass("composite");
    // 6. Spray: the isolated particles as white droplets, depth-tested against the surface.
    if (style.sprayBelow > 0.f) drawParticles(camera, style, 0, false, 2);
    drawWalls(camera, style, true);  // glass over the surface, depth-tested against it
    markPass("spray_glass");
    drawScreen(camera, style);
    markPass("overlay");
}

void Renderer::drawScreen(const Camera&, const FrameStyle& style) {
    std::vector<ScreenVertex> v;
    if (style.colorBar) {
        const ColorBarLayout l = colorBarLayout(m_width, m_height, style.rangeMin, style.rangeMax);
        const float s = float(l.textScale);
        // A dark frame, then the bar: map coordinate 1 at the top, 0 at the bottom.
        const float fx0 = l.x0 - s, fy0 = l.y0 - s, fx1 = l.x1 + s, fy1 = l.y1 + s;
        for (auto [x, y] : {std::pair{fx0, fy0}, {fx1, fy0}, {fx1, fy1}, {fx0, fy0}, {fx1, fy1}, {fx0, fy1}})
            v.push_back({x, y, 0.f, 0.f, 0.f, 1.f});
        const float x0 = float(l.x0), x1 = float(l.x1), y0 = float(l.y0), y1 = float(l.y1);
        if (style.uniformFluid) {
            for (auto [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}})
                v.push_back({x, y, 0.25f, 0.45f, 0.85f, 1.f});
        } else {
            const ScreenVertex quad[6] = {{x0, y0, 1, 0, 0, -1}, {x1, y0, 1, 0, 0, -1},
                                          {x1, y1, 0, 0, 0, -1}, {x0, y0, 1, 0, 0, -1},
                                          {x1, y1, 0, 0, 0, -1}, {x0, y1, 0, 0, 0, -1}};
            v.insert(v.end(), quad, quad + 6);
            for (const ColorBarTick& t : l.ticks) {
                // Tick mark, and the label right-aligned to its left (glyphs are ~7 px tall).
                for (auto [x, y] : {std::pair{x0 - 4 * s, t.y - 0.5f * s}, {x0, t.y - 0.5f * s},
                                    {x0, t.y + 0.5f * s}, {x0 - 4 * s, t.y - 0.5f * s},
                                    {x0, t.y + 0.5f * s}, {x0 - 4 * s, t.y + 0.5f * s}})
                    v.push_back({x, y, 0.95f, 0.95f, 0.95f, 1.f});
                appendLabel(v, t.label, x0 - 6 * s - textWidth(t.label, s), t.y - 3.5f * s, s);
            }
        }
        const float tw = textWidth(style.barTitle, s);
        appendLabel(v, style.barTitle, std::min(x1 - tw, m_width - tw - 2 * s), y0 - 14 * s, s);
    }
    const float s = float(std::max(1, int(std::lround(m_height / 360.0))));
    float y = 8 * s;
    for (const std::string& line : style.textLines) {
        appendLabel(v, line, 8 * s, y, s);
        y += 11 * s;
    }
    if (v.empty()) return;
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    const ShaderProgram& p = *m_screen;
    glUseProgram(p.id());
    setColormap(p);
    glUniform2f(p.uniform("uViewport"), float(m_width), float(m_height));
    glBindVertexArray(m_screenVao);
    glBindBuffer(GL_ARRAY_BUFFER, m_screenVbo);
    glBufferData(GL_ARRAY_BUFFER, v.size() * sizeof(ScreenVertex), v.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(v.size()));
    glBindVertexArray(0);
    glDisable(GL_BLEND);
}

Image Renderer::readColor() {
    const double t = nowMs();
    glBindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    // Frames are opaque whatever blending did to the alpha channel (the ImGui backend's included):
    // alpha set to 1 by a clear of that channel alone, on the GPU, not by a loop over the pixels.
    const GLboolean scissor = glIsEnabled(GL_SCISSOR_TEST);
    glDisable(GL_SCISSOR_TEST);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    glClearColor(0.f, 0.f, 0.f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    if (scissor) glEnable(GL_SCISSOR_TEST);
    // Read into a pixel-pack buffer and copy the rows once, flipped, from its mapping: a read into
    // client memory costs the driver a staging copy, and the flip a second one (at 1080p on an H100
    // the read-back went from 7.0-7.7 to 4.8-5.0 ms; docs/BENCHMARKS.md).
    const size_t row = size_t(m_width) * 4, bytes = row * m_height;
    if (!m_packBuffer) {
        glGenBuffers(1, &m_packBuffer);
        glBindBuffer(GL_PIXEL_PACK_BUFFER, m_packBuffer);
        glBufferData(GL_PIXEL_PACK_BUFFER, GLsizeiptr(bytes), nullptr, GL_STREAM_READ);
    }
    glBindBuffer(GL_PIXEL_PACK_BUFFER, m_packBuffer);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, m_width, m_height, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glCheck("glReadPixels");
    const auto* raw = static_cast<const uint8_t*>(
        glMapBufferRange(GL_PIXEL_PACK_BUFFER, 0, GLsizeiptr(bytes), GL_MAP_READ_BIT));
    if (!raw) {
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        throw Error("OpenGL: the frame's pixel-pack buffer could not be mapped");
    }
    Image img;
    img.width = m_width;
    img.height = m_height;
    img.rgba.resize(bytes);
    for (int y = 0; y < m_height; ++y)  // GL rows run bottom-up
        std::memcpy(&img.rgba[y * row], raw + (m_height - 1 - y) * row, row);
    glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);  // later reads (readDepth, textures) into client memory
    m_timings.readbackMs = nowMs() - t;
    return img;
}

std::vector<float> Renderer::readDepth() {
    glBindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    std::vector<float> raw(size_t(m_width) * m_height), out(raw.size());
    glReadPixels(0, 0, m_width, m_height, GL_DEPTH_COMPONENT, GL_FLOAT, raw.data());
    glCheck("glReadPixels(depth)");
    for (int y = 0; y < m_height; ++y)
        std::memcpy(&out[size_t(y) * m_width], &raw[size_t(m_height - 1 - y) * m_width],
                    m_width * sizeof(float));
    return out;
}

}  // namespace orilla::render
