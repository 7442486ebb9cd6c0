// The interactive session behind `orilla view` and `orilla serve`: a simulation thread that steps
// as fast as it can and publishes the latest frame, and a front end that draws that frame with
// the control panel (render/panel.h) and carries out what the panel asks. The front end never
// waits for a step, so the panel stays responsive however slow the step is; the simulation never
// waits for a frame. GL and ImGui live on the front end's thread, the simulation (and the CPU
// thread pool it drives) on its own: the particles are packed for drawing by the simulation
// thread, between two steps.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/render_support.h"
#include "render/panel.h"
#include "render/renderer.h"
#include "sim/params.h"
#include "sim/simulation.h"

namespace orilla::render {
class VideoWriter;
}

namespace orilla::app {

// The hand: the scene's boundary named "hand", dragged with the mouse in Hand mode. Its velocity
// follows the cursor (the distance to it over kHandResponse of simulated time), at most
// kHandMaxSpeed; tests/physics/hand_test.cpp drags it at that speed through the fluid.
constexpr float kHandMaxSpeed = 1.0f;   // m/s
constexpr float kHandResponse = 0.05f;  // s

struct InteractiveOptions {
    std::string scenePath;
    std::vector<std::string> overrides;  // --set: the first scene only
    std::string backend = "auto";
    std::string outDir;     // screenshots and recordings; default out/<scene>/interactive
    std::string presetDir;  // the picker's presets; default assets/scenes beside the scene
};

// The latest state for drawing, published by the simulation thread.
struct SimFrame {
    uint64_t sequence = 0;     // one more per published frame
    uint64_t generation = 0;   // one more per rebuilt or restarted simulation
    std::vector<Vec4> packed;  // fluid particles in render::packFluid's layout
    float radius = 0;
    ColorField field = ColorField::Velocity;
    std::shared_ptr<const BoundarySamples> boundary;  // new with each generation
    std::shared_ptr<const std::vector<BoundaryTriangles>> walls;  // new with each generation
    std::vector<RigidMotion> poses;                               // every boundary's transform in this frame
    SceneDesc scene;
    double time = 0;
    long step = 0;
    int fluidCount = 0, boundaryCount = 0;
    std::string method, device;
    Range defaultRange{0, 1};  // of `field`, for this scene
    // The hand (the boundary named "hand"), if the scene has one: where its box is now, and the
    // box its centre must stay in (the tank, less the hand's half size and a spacing).
    bool hasHand = false;
    Box hand, handLimits;
};

struct SessionStatus {
    bool playing = false;
    std::string message;
    std::string scenePath;
    std::vector<float> densityErrorMax, iterations, msStep;  // the last steps, oldest first
    double stepsPerSecond = 0;
    long step = 0;  // the simulation's own step (the shown frame may be one behind)
};

class SimulationThread {
public:
    // Loads the scene and builds the simulation on the calling thread (errors surface before a
    // window opens), then starts stepping (playing unless told otherwise).
    SimulationThread(const InteractiveOptions& options, bool playing);
    ~SimulationThread();
    SimulationThread(const SimulationThread&) = delete;
    SimulationThread& operator=(const SimulationThread&) = delete;

    void play(bool on);
    void stepOnce();
    void reset();                               // the current parameters, from the initial state
    void load(const std::string& path);         // another scene file
    void applyLive(const SceneDesc& scene);     // rebuilt around the current particles
    void applyRestart(const SceneDesc& scene);  // rebuilt from the initial state
    void setField(ColorField field);
    void setHandVelocity(Vec3 velocity);  // the hand's velocity from the next step on

    uint64_t published() const;  // the latest frame's sequence
    // Copies the latest frame into `frame` when it is newer than frame.sequence.
    bool latest(SimFrame& frame);
    SessionStatus status() const;
    // Waits until the simulation thread has handled every command posted so far (tests).
    void settle();

private:
    struct Command {
        enum class Kind { Play, Pause, Step, Reset, Load, Live, Restart, Field, Hand } kind;
        std::string path{};
        std::optional<SceneDesc> scene{};
        ColorField field = ColorField::Velocity;
        Vec3 velocity{};
    };
    void post(Command c);
    void loop();
    void rebuild(const SceneDesc& scene, bool carryState);
    void publish();  // simulation thread, between steps
    void findHand();

    InteractiveOptions m_options;
    Backend m_backend;
    std::unique_ptr<Simulation> m_sim;  // the simulation thread's (the constructor's before it)
    SceneDesc m_scene;
    std::string m_scenePath;
    ColorField m_field;
    uint64_t m_generation = 1;
    std::shared_ptr<const BoundarySamples> m_boundary;
    std::shared_ptr<const std::vector<BoundaryTriangles>> m_walls;
    Buffer<Vec4> m_staging;  // packFluid's output on the simulation's backend
    int m_hand = -1;         // the index of the boundary named "hand", or -1
    Vec3 m_handVelocity;
    bool m_boundaryMoved = false;  // the samples moved since m_boundary was taken

    mutable std::mutex m_mutex;
    std::condition_variable m_wake, m_idle;
    std::deque<Command> m_commands;
    long m_posted = 0, m_handled = 0;
    bool m_stop = false, m_playing = false, m_frameTaken = true, m_dirty = true;
    SimFrame m_frame;  // guarded by m_mutex
    SessionStatus m_status;
    std::deque<double> m_stepTimes;  // wall seconds of the last steps (steps/s)
    std::thread m_thread;
};

// Draws the latest frame and the panel into a renderer's framebuffer and acts on the panel: the
// window and the served page are two hosts of it. Needs a current GL context.
class InteractiveFrontEnd {
public:
    InteractiveFrontEnd(SimulationThread& session, const InteractiveOptions& options, int width, int height);
    ~InteractiveFrontEnd();

    void input(const render::InputEvent& e) { m_panel->input(e); }
    void resize(int width, int height);
    // One frame: picks up the newest simulation frame, draws it and the panel; `seconds` since
    // the last frame (the panel's animations and the frame rate it shows).
    void frame(double seconds);
    render::Renderer& renderer() { return *m_renderer; }
    const render::Panel& panel() const { return *m_panel; }
    const SimFrame& shown() const { return m_frame; }
    const render::ViewSettings& view() const { return m_view; }
    const std::string& outDir() const { return m_out; }
    long framesDrawn() const { return m_frames; }
    double framesPerSecond() const { return m_fps; }  // smoothed over the last frames
    int width() const { return m_renderer->width(); }
    int height() const { return m_renderer->height(); }
    bool inputPending() const { return m_panel->inputPending(); }
    void stopRecording();

private:
    void act(const render::PanelActions& a);
    void dragHand(float x, float y);
    std::string nextName(const std::string& stem, const std::string& ext);

    SimulationThread& m_session;
    InteractiveOptions m_options;
    std::unique_ptr<render::Renderer> m_renderer;
    std::unique_ptr<render::Panel> m_panel;
    SimFrame m_frame;
    uint64_t m_boundaryGeneration = 0;
    const BoundarySamples* m_boundaryShown = nullptr;
    const std::vector<BoundaryTriangles>* m_wallsShown = nullptr;
    render::ViewSettings m_view;
    // The camera and colours follow a newly loaded scene: the first frame of a generation
    // after m_viewAfter.
    bool m_viewFromScene = true;
    uint64_t m_viewAfter = 0;
    bool m_rangeFromField = false;  // the colour field changed: its default range when it arrives
    std::string m_out;
    std::vector<std::string> m_presets;
    long m_frames = 0;
    double m_fps = 0, m_frameSeconds = 0;
    bool m_screenshot = false;
    std::string m_note;
    // Recording: PNG frames into a folder and an MP4 beside it.
    bool m_recording = false;
    std::string m_recordDir;
    long m_recorded = 0;
    std::unique_ptr<render::VideoWriter> m_video;
};

// [SECTION] what `orilla view` and `orilla serve` share

struct FrontEndOptions {
    InteractiveOptions session;
    int width = 1280, height = 720;
    bool paused = false;  // --paused: start paused
    long frames = -1;     // --frames N: quit after N frames (scripts, tests)
    std::string report;   // --report FILE: the session's state at exit (JSON)
    std::string script;   // --script FILE: timed input events (view)
};
// SCENE --backend --set --out --size --paused --frames --report --script, and the command's own
// flags through `own` (as parseSceneCommand). Throws UsageError naming the flag.
void parseFrontEndArgs(int argc, char** argv, FrontEndOptions& o,
                       const std::function<bool(const std::string& flag, Args& args)>& own);

// One input event from JSON: {"type": "mousemove"|"mousedown"|"mouseup"|"wheel"|"keydown"|
// "keyup"|"char", "x", "y", "button" (0..2), "delta" (wheel), "key" (a KeyboardEvent.key name),
// "char" (one character)}. Coordinates must lie within width x height. Throws Error naming
// `where` and the field.
render::InputEvent parseInputEvent(const Json& j, int width, int height, const std::string& where);

// A script of input events by frame: [{"frame": 30, "click": "Pause"}, {"frame": 40, "click":
// "solver.eta", "at": 0.25}, {"frame": 50, "event": {...parseInputEvent...}}, {"frame": 60,
// "key": "Enter"}, {"frame": 70, "text": "0.5"}]. A click names a widget (a button's label, a
// parameter's key, a section's title) and lands at `at` of its width (default the middle).
struct ScriptStep {
    long frame = 0;
    std::string click;
    float at = 0.5f;
    std::vector<render::InputEvent> events;
};
std::vector<ScriptStep> readScript(const std::string& path, int width,
                                   int height);  // throws Error naming the file
// Queues the steps due at `frame` (clicks need the panel's widgets of the frames before).
void playScript(const std::vector<ScriptStep>& script, long frame, InteractiveFrontEnd& view);

// The state at the end: frames, playing, time, step, the parameters, the camera, the widgets.
Json sessionReport(const InteractiveFrontEnd& view, const SimulationThread& sim, const std::string& gl);

}  // namespace orilla::app
