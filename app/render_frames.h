// The parts of `orilla render`'s frame loop: which frames and when (FrameSchedule), drawing one
// (FrameDrawer: the GL context, the renderer, the style, the overlay; the camera comes per frame),
// the time each part of a frame takes (RenderTimings) and the progress line (RenderProgress).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/progress.h"
#include "app/render_output.h"
#include "render/camera.h"
#include "render/egl_context.h"
#include "render/overlay.h"
#include "render/renderer.h"
#include "sim/simulation.h"

namespace orilla::app {

struct RenderOptions;

// Frame k shows the first simulated state at or after t0 + k/fps; frames first..end-1 (end < 0:
// up to --steps, plus the final state).
struct FrameSchedule {
    double t0 = 0;
    int fps = 30;
    long first = 0, end = -1;
    std::optional<long> steps;  // --steps: the step to simulate up to

    // A fresh render starts at the current state; one that continues keeps the earlier render's t0
    // (a render.json without one: the snapshot holds the state of its last frame). --frames N:
    // N more; else up to --time / the scene's duration, or up to --steps.
    static FrameSchedule make(const RenderOptions& options, const RenderPlan& plan, const SceneDesc& scene,
                              double now);
    double due(long k) const { return t0 + double(k) / fps; }
    bool done(long k) const { return end >= 0 && k >= end; }
    double fraction(long k, long step) const;  // of the work, for the progress line
};

class FrameDrawer {
public:
    // The GL context and the renderer (its shaders compile here, before any output exists).
    FrameDrawer(const RenderOptions& options, const SceneDesc& scene, int width, int height);
    ~FrameDrawer();
    // The simulation's boundary samples, the colour range and the overlay.
    void attach(Simulation& sim);
    // Density and pressure exist only where a step evaluated them: at t = 0 and at a snapshot
    // (the step attach() saw) no step has. A frame there coloured by them is drawn from a
    // throwaway copy of the simulation that took one step from this state: the fluid at the
    // positions that step evaluated (these positions) with its density and pressure. The
    // simulation itself is untouched (frames never change the physics).
    // A state was loaded into `sim` (a snapshot): its density and pressure are not evaluated,
    // unless it carried them (a render snapshot after step 0: its last step's evaluation).
    void loaded(const Simulation& sim, bool evaluated = false);
    // One frame of `sim` seen by `camera` (a static pose: cameraAt(path, t), sim/camera_path.h).
    render::Image draw(Simulation& sim, int fps, const CameraDesc& camera);

    const render::Renderer& renderer() const { return m_renderer; }
    const std::string& glDescription() const { return m_glDescription; }
    ColorField field() const { return m_style.field; }
    float rangeMin() const { return m_style.rangeMin; }
    float rangeMax() const { return m_style.rangeMax; }

private:
    const RenderOptions& m_options;
    const SceneDesc& m_scene;
    int m_width, m_height, m_ss;
    render::EglContext m_gl;
    std::string m_glDescription;
    render::Renderer m_renderer;
    render::FrameStyle m_style;
    std::unique_ptr<render::Overlay> m_imgui;
    long m_unevaluatedStep = -1;  // the step whose density and pressure no step has evaluated
    long m_evaluatedFrom = -1;    // the step m_evaluation stepped from
    std::unique_ptr<Simulation> m_evaluation;
};

// Per frame part, in milliseconds: the renderer's (pack, map, unmap, upload, impostor pass,
// readback), encode (the render thread's wait to hand the frame to the PNG and video encoders)
// and the whole frame.
class RenderTimings {
public:
    void add(const render::FrameTimings& renderer, double encodeMs, double frameMs);
    // The frames of the loop over its wall time, simulation and the encoders' last frames included.
    void setThroughput(long frames, double seconds);
    Json medians() const;
    double framesPerSecond() const { return m_seconds > 0 ? m_frames / m_seconds : 0; }
    // The medians over the frames after the first (which carries shader compilation), and minima.
    void print(long frames, int width, int height, const Simulation& sim, const FrameDrawer& drawer) const;
    bool empty() const { return m_ms.empty(); }
    // How many frames drew the fluid's impostors each way ("splats": 300, ...).
    Json impostorFrames() const { return Json(m_impostors); }

private:
    std::map<std::string, std::vector<double>> m_ms;
    std::map<std::string, long> m_impostors;
    long m_frames = 0;
    double m_seconds = 0;
};

class GoldenCheck;

// OUT/render.json: written when the frames start (status "rendering": a render killed outright
// still says how to continue it) and when they end.
class RenderInfo {
public:
    RenderInfo(std::string outDir, const FrameDrawer& drawer, const RenderPlan& plan,
               const FrameSchedule& schedule, const Simulation& sim);
    void finish(const std::string& status, long frames, const FrameDrawer& drawer, const FrameSink& sink,
                const GoldenCheck* golden, const RenderTimings& timings);

private:
    std::string m_out;
    Json m_info;
};

class RenderProgress {
public:
    RenderProgress(bool quiet, const FrameSchedule& schedule) : m_quiet(quiet), m_schedule(schedule) {}
    void show(long k, const Simulation& sim, bool force);
    void endLine();  // before a message that follows the progress line
    bool onTerminal() const { return !m_quiet && m_line.tty(); }
    double elapsed() const { return m_line.elapsed(); }

private:
    bool m_quiet;
    const FrameSchedule& m_schedule;
    ProgressLine m_line;
    long m_lastShown = -1;
};

}  // namespace orilla::app
