#include "app/render_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/golden.h"
#include "app/render_command.h"
#include "app/render_support.h"
#include "app/text.h"
#include "sim/core/memory.h"
#include "sim/params.h"
#include "sim/scene_loader.h"

namespace orilla::app {

namespace {

render::OverlayRows overlayRows(const Simulation& sim, const std::string& gl) {
    const StepStats& s = sim.stats();
    const SceneDesc& sc = sim.scene();
    const BoundaryMethodParams& b = sc.boundary;
    render::OverlayRows rows = {
        {"time", fmt("%.4f s", sim.time())},
        {"step", std::to_string(sim.stepIndex())},
        {"particles",
         std::to_string(sim.fluidCount()) + " fluid + " + std::to_string(sim.boundaryCount()) + " boundary"},
        {"ms/step", fmt("%.2f", s.msStep)},
        {"density error",
         fmt("mean %.3f%%", 100 * s.densityErrorMean) + fmt(", max %.3f%%", 100 * s.densityErrorMax)},
        {"solver", enumName(sc.solver.type) +
                       (sc.solver.type == SolverType::Pcisph
                            ? fmt(" (eta %.3g)", sc.solver.eta) + " iter " + std::to_string(s.iterations)
                            : "")},
        {"boundary", std::string(sim.boundaryModelName()) + ", " + enumName(b.reading)},
        {"  spacing", fmt("%.3g R_f", b.spacing)},
        {"  radius", fmt("%.3g R_f", b.radiusFactor)},
        {"  offset", fmt("%.3g R_f", sim.derived().boundarySampleOffset /
                                         std::max(1e-12f, sim.derived().particleRadius))},
    };
    // The active method's parameters that differ from its reading's defaults, from the parameter
    // table (every method alike; all of Perea-Cordero's switches would cover the picture).
    SceneDesc defaults;
    if (b.reading == Reading::PaperLiteral) applyPaperLiteralReading(defaults.boundary);
    const std::string prefix = std::string("boundary.") + enumName(b.method) + ".";
    bool any = false;
    for (const ParamInfo& p : sceneParamTable().entries) {
        if (p.key.rfind(prefix, 0) != 0) continue;
        const Json v = p.get(&sc);
        if (v == p.get(&defaults)) continue;
        rows.push_back({"  " + p.key.substr(prefix.size()), v.is_string() ? v.get<std::string>() : v.dump()});
        any = true;
    }
    if (!any) rows.push_back({"  switches", "the reading's defaults"});
    rows.push_back({"device", deviceDescription(sim.backend())});
    rows.push_back({"GL", gl.substr(0, gl.find(" (OpenGL"))});
    return rows;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

// [SECTION] schedule --------------------------------------------------------------------------

FrameSchedule FrameSchedule::make(const RenderOptions& o, const RenderPlan& plan, const SceneDesc& scene,
                                  double now) {
    FrameSchedule s;
    s.fps = plan.fps;
    s.first = plan.firstFrame;
    s.t0 = plan.t0 ? *plan.t0 : plan.continuing ? now - double(s.first - 1) / s.fps : now;
    s.steps = o.run.steps;
    if (o.frames) {
        s.end = s.first + *o.frames;
    } else if (!o.run.steps) {
        const double end = o.run.time.value_or(scene.time.duration);
        s.end = std::max(plan.continuing ? s.first : 1l, long(std::floor((end - s.t0) * s.fps + 1e-6)) + 1);
    }
    return s;
}

double FrameSchedule::fraction(long k, long step) const {
    const double f =
        end > 0 ? double(k - first) / std::max(1l, end - first) : double(step) / std::max(1l, *steps);
    return std::clamp(f, 1e-9, 1.0);
}

// [SECTION] drawing ---------------------------------------------------------------------------

FrameDrawer::FrameDrawer(const RenderOptions& o, const SceneDesc& scene, int width, int height)
    : m_options(o),
      m_scene(scene),
      m_width(width),
      m_height(height),
      m_ss(o.supersample),
      m_glDescription(m_gl.description()),
      m_renderer(width * o.supersample, height * o.supersample) {
    m_renderer.setEnvironment(scene.render.environment);  // a bad image fails before any output
}

FrameDrawer::~FrameDrawer() = default;

void FrameDrawer::loaded(const Simulation& sim, bool evaluated) {
    m_unevaluatedStep = evaluated ? -1 : sim.stepIndex();
}

void FrameDrawer::attach(Simulation& sim) {
    uploadBoundary(m_renderer, sim);
    applySceneLook(m_style, sim.scene(), sim.scene().render);
    const ColorField field =
        m_options.color ? render::parseColorField(*m_options.color) : m_scene.output.color;
    // Text and the colour bar scale with the framebuffer's height: supersampling keeps the layout
    // (up to the rounding of the text scale).
    const Range def = defaultRange(field, sim);
    m_style.field = field;
    m_style.rangeMin = m_options.rangeMin.value_or(def.lo);
    m_style.rangeMax = m_options.rangeMax.value_or(def.hi);
    m_style.surface = m_options.surface;
    // The water surface shows the field only when tinted by it (render.surface_field).
    m_style.colorBar = m_options.colorBar && (!m_options.surface || m_style.surfaceField);
    m_style.barTitle = std::string(enumName(field)) + " [" + render::colorFieldUnit(field) + "]";
    if (field == ColorField::Boundary && !sim.fluidView().wallFlags) {
        // The boundary-interaction flag is the restricting model's (perea_cordero); Akinci's
        // wall acts through forces and flags nothing.
        m_style.uniformFluid = true;
        m_style.barTitle = std::string("boundary flag: not provided by ") + sim.boundaryModelName();
        std::fprintf(stderr,
                     "orilla render: --color boundary: %s has no per-particle interaction "
                     "flag; fluid drawn in one colour\n",
                     sim.boundaryModelName());
    }
    m_unevaluatedStep = sim.stepIndex();
    if (m_options.overlay && render::Overlay::available())
        m_imgui = std::make_unique<render::Overlay>(float(m_height * m_ss) / 720.f);  // 13 px at 720 lines
    else if (m_options.overlay)
        std::fprintf(stderr, "orilla render: built without Dear ImGui: the overlay is plain text\n");
}

render::Image FrameDrawer::draw(Simulation& sim, int fps, const CameraDesc& pose) {
    updateBoundary(m_renderer, sim, m_style);  // moving and dynamic boundaries where they are now
    const render::Camera camera = render::Camera::orbit(pose, float(m_width) / m_height);
    FluidView fluid = sim.fluidView();
    // The spray is told by the density too.
    const bool needsEvaluation = m_style.field == ColorField::Pressure ||
                                 m_style.field == ColorField::Density ||
                                 m_style.field == ColorField::DensityError ||
                                 (m_style.surface && m_style.sprayBelow > 0.f);
    if (needsEvaluation && sim.stepIndex() == m_unevaluatedStep) {
        if (!m_evaluation) m_evaluation = std::make_unique<Simulation>(sim.scene(), sim.backend());
        if (m_evaluatedFrom != sim.stepIndex()) {
            m_evaluation->setState(sim.state());
            m_evaluation->step();
            m_evaluatedFrom = sim.stepIndex();
        }
        fluid = m_evaluation->fluidView();
        fluid.x = fluid.xEval;  // where they were evaluated: this state's positions (symplectic Euler)
    } else {
        m_evaluation.reset();
        m_evaluatedFrom = -1;
    }
    m_renderer.setFluid(sim.backend(), fluid, m_style.field, m_scene.fluid.restDensity,
                        sim.derived().particleRadius);
    if (m_options.overlay && !m_imgui) {
        m_style.textLines.clear();
        for (const auto& [key, value] : overlayRows(sim, m_glDescription))
            m_style.textLines.push_back(key + ": " + value);
    }
    m_renderer.draw(camera, m_style);
    if (m_imgui) {
        // The panel keeps clear of the domain (the tank) on screen: its corners' bounding box.
        const int w = m_width * m_ss, h = m_height * m_ss;
        const Box& d = sim.derived().domain;
        render::ScreenRect keep{float(w), float(h), 0.f, 0.f};
        for (int c = 0; c < 8; ++c) {
            const Vec3 corner =
                makeVec3(c & 1 ? d.max.x : d.min.x, c & 2 ? d.max.y : d.min.y, c & 4 ? d.max.z : d.min.z);
            const render::ScreenPoint p = render::project(camera, corner, w, h);
            keep.x0 = std::min(keep.x0, p.x), keep.x1 = std::max(keep.x1, p.x);
            keep.y0 = std::min(keep.y0, p.y), keep.y1 = std::max(keep.y1, p.y);
        }
        m_imgui->draw(w, h, 1.f / fps, "orilla " + m_scene.name, overlayRows(sim, m_glDescription), keep);
    }
    return render::downsample(m_renderer.readColor(), m_ss);
}

// [SECTION] timings and progress --------------------------------------------------------------

void RenderTimings::add(const render::FrameTimings& t, double encodeMs, double frameMs) {
    m_ms["pack_ms"].push_back(t.packMs);
    m_ms["map_ms"].push_back(t.mapMs);
    m_ms["unmap_ms"].push_back(t.unmapMs);
    m_ms["upload_ms"].push_back(t.uploadMs);
    m_ms["impostor_gpu_ms"].push_back(t.impostorMs);
    m_ms["readback_ms"].push_back(t.readbackMs);
    m_ms["encode_ms"].push_back(encodeMs);
    m_ms["frame_ms"].push_back(frameMs);
    ++m_impostors[render::impostorsName(t.impostors)];
    for (const auto& [pass, ms] : t.passMs) m_ms["gpu_" + pass + "_ms"].push_back(ms);
}

void RenderTimings::setThroughput(long frames, double seconds) {
    m_frames = frames;
    m_seconds = seconds;
}

Json RenderTimings::medians() const {
    Json j = Json::object();
    for (const auto& [name, v] : m_ms) j[name] = median(v);
    return j;
}

void RenderTimings::print(long frames, int width, int height, const Simulation& sim,
                          const FrameDrawer& d) const {
    std::printf("timings over %ld frames (%d x %d, %d fluid particles, %s, interop %s):\n", frames, width,
                height, sim.fluidCount(), d.glDescription().c_str(),
                d.renderer().usesInterop() ? "on" : "off");
    for (const auto& [name, v] : m_ms) {
        // The first frame carries shader compilation and first-touch costs.
        std::vector<double> warm(v.begin() + (v.size() > 1 ? 1 : 0), v.end());
        std::printf("  %-20s median %9.4f  min %9.4f\n", name.c_str(), median(warm),
                    *std::min_element(warm.begin(), warm.end()));
    }
    std::printf("  %-20s %.3f (%ld frames in %.2f s, the encoders drained)\n", "frames/s", framesPerSecond(),
                m_frames, m_seconds);
    std::printf("  %-20s", "impostors");
    for (const auto& [kind, count] : m_impostors) std::printf(" %s in %ld frames", kind.c_str(), count);
    std::printf("\n");
}

// [SECTION] render.json -----------------------------------------------------------------------

RenderInfo::RenderInfo(std::string outDir, const FrameDrawer& d, const RenderPlan& plan,
                       const FrameSchedule& schedule, const Simulation& sim)
    : m_out(std::move(outDir)) {
    Json& i = m_info;
    i["gl"] = d.glDescription();
    i["size"] = {plan.width, plan.height};
    i["fps"] = plan.fps;
    i["t0"] = schedule.t0;
    i["first_frame"] = schedule.first;
    i["frames"] = schedule.first;
    i["color"] = enumName(d.field());
    i["range"] = {d.rangeMin(), d.rangeMax()};
    i["fluid_particles"] = sim.fluidCount();
    i["boundary_particles"] = sim.boundaryCount();
    if (!plan.video.empty()) i["video"] = {{"file", plan.video}};
    if (plan.views.size() > 1 || !plan.views.front().empty()) i["views"] = plan.views;  // frames/<view>/
    i["status"] = "rendering";
    writeRenderInfo(m_out, i);
}

void RenderInfo::finish(const std::string& status, long frames, const FrameDrawer& d, const FrameSink& sink,
                        const GoldenCheck* golden, const RenderTimings& timings) {
    Json& i = m_info;
    i["interop"] = d.renderer().usesInterop();
    if (!d.renderer().interopNote().empty()) i["interop_note"] = d.renderer().interopNote();
    i["frames"] = frames;
    i["status"] = status;
    if (i.contains("video")) {
        i["video"]["codec"] = sink.videoNote();
        i["video"]["frames"] = sink.videoFrames();
    }
    if (golden) i["compare"] = golden->report();
    i["median"] = timings.medians();
    i["frames_per_second"] = timings.framesPerSecond();
    i["impostors"] = timings.impostorFrames();
    writeRenderInfo(m_out, i);
}

void RenderProgress::show(long k, const Simulation& sim, bool force) {
    if (m_quiet || (force && m_lastShown == k) || !m_line.due(force)) return;
    m_lastShown = k;
    const double fraction = m_schedule.fraction(k, sim.stepIndex());
    const int bar = 24, filled = int(fraction * bar);
    std::string b(bar, '.');
    std::fill_n(b.begin(), filled, '#');
    char of[32] = "";
    if (m_schedule.end > 0) std::snprintf(of, sizeof(of), "/%ld", m_schedule.end);
    const bool tty = m_line.tty();
    std::fprintf(stderr, "%s[%s] %3.0f%%  frame %ld%s  t %.3f s  step %ld  ETA %s%s", tty ? "\r" : "",
                 b.c_str(), 100 * fraction, k, of, sim.time(), sim.stepIndex(),
                 m_line.remaining(fraction).c_str(), tty ? "  " : "\n");
}

void RenderProgress::endLine() {
    if (onTerminal()) std::fprintf(stderr, "\n");
}

}  // namespace orilla::app
