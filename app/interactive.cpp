#include "app/interactive.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "app/cli.h"
#include "app/text.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/particle_pack.h"
#include "render/video_writer.h"
#include "sim/core/error.h"
#include "sim/scene_loader.h"

namespace fs = std::filesystem;

namespace orilla::app {

namespace {
constexpr size_t kHistory = 240;  // steps shown by the plots

std::string numbered(const char* format, long k) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), format, k);
    return buf;
}

void pushBounded(std::vector<float>& v, float x) {
    if (v.size() >= kHistory) v.erase(v.begin());
    v.push_back(x);
}
}  // namespace

// [SECTION] the simulation thread -------------------------------------------------------------

SimulationThread::SimulationThread(const InteractiveOptions& options, bool playing)
    : m_options(options), m_backend(parseBackend(options.backend)) {
    m_scenePath = options.scenePath;
    m_scene = loadScene(options.scenePath, options.overrides);
    m_sim = std::make_unique<Simulation>(m_scene, m_backend);
    m_field = m_scene.output.color;
    m_boundary = std::make_shared<BoundarySamples>(boundarySamples(*m_sim));
    m_walls = std::make_shared<std::vector<BoundaryTriangles>>(boundaryWalls(m_sim->scene()));
    findHand();
    m_staging.setBackend(m_backend);
    m_playing = playing;
    m_status.scenePath = m_scenePath;
    publish();
    m_dirty = false;
    m_thread = std::thread([this] { loop(); });
}

SimulationThread::~SimulationThread() {
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_stop = true;
    }
    m_wake.notify_all();
    m_thread.join();
}

void SimulationThread::post(Command c) {
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_commands.push_back(std::move(c));
        ++m_posted;
    }
    m_wake.notify_all();
}

void SimulationThread::play(bool on) { post({.kind = on ? Command::Kind::Play : Command::Kind::Pause}); }
void SimulationThread::stepOnce() { post({.kind = Command::Kind::Step}); }
void SimulationThread::reset() { post({.kind = Command::Kind::Reset}); }
void SimulationThread::load(const std::string& path) { post({.kind = Command::Kind::Load, .path = path}); }
void SimulationThread::applyLive(const SceneDesc& s) { post({.kind = Command::Kind::Live, .scene = s}); }
void SimulationThread::applyRestart(const SceneDesc& s) { post({.kind = Command::Kind::Restart, .scene = s}); }
void SimulationThread::setHandVelocity(Vec3 v) { post({.kind = Command::Kind::Hand, .velocity = v}); }
void SimulationThread::setField(ColorField f) { post({.kind = Command::Kind::Field, .field = f}); }

uint64_t SimulationThread::published() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_frame.sequence;
}

bool SimulationThread::latest(SimFrame& frame) {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_frameTaken = true;
    m_wake.notify_all();
    if (m_frame.sequence <= frame.sequence) return false;
    frame = m_frame;
    return true;
}

SessionStatus SimulationThread::status() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    SessionStatus s = m_status;
    s.playing = m_playing;
    return s;
}

void SimulationThread::settle() {
    std::unique_lock<std::mutex> lock(m_mutex);
    const long target = m_posted;
    m_idle.wait(lock, [&] { return m_handled >= target || m_stop; });
}

// Builds the simulation of `scene`; with carryState the current particles (positions,
// velocities, time) move into it. A scene the particles do not fit (another count) restarts.
void SimulationThread::rebuild(const SceneDesc& scene, bool carryState) {
    auto next = std::make_unique<Simulation>(scene, m_backend);
    std::string note;
    if (carryState) {
        try {
            next->setState(m_sim->state());
        } catch (const Error& e) {
            note = std::string("restarted: the current particles do not fit the new parameters (") +
                   e.what() + ")";
        }
    }
    m_sim = std::move(next);
    m_scene = scene;
    ++m_generation;
    findHand();
    m_boundary = std::make_shared<BoundarySamples>(boundarySamples(*m_sim));
    m_walls = std::make_shared<std::vector<BoundaryTriangles>>(boundaryWalls(m_sim->scene()));
    std::lock_guard<std::mutex> lock(m_mutex);
    if (!carryState || !note.empty()) {
        m_status.densityErrorMax.clear();
        m_status.iterations.clear();
        m_status.msStep.clear();
    }
    m_status.message = note;
    m_status.step = m_sim->stepIndex();
    m_dirty = true;
}

void SimulationThread::publish() {
    SimFrame f;
    const FluidView view = m_sim->fluidView();
    f.packed.resize(view.n);
    if (m_backend == Backend::Cpu) {
        render::packFluid(m_backend, view, m_field, m_scene.fluid.restDensity, f.packed.data());
    } else {
        m_staging.resize(view.n);
        render::packFluid(m_backend, view, m_field, m_scene.fluid.restDensity, m_staging.data());
        f.packed = m_staging.download();
    }
    f.radius = m_sim->derived().particleRadius;
    f.field = m_field;
    f.boundary = m_boundary;
    f.generation = m_generation;
    f.scene = m_scene;
    f.time = m_sim->time();
    f.step = m_sim->stepIndex();
    f.fluidCount = m_sim->fluidCount();
    f.boundaryCount = m_sim->boundaryCount();
    f.method = m_sim->boundaryModelName();
    f.device = deviceDescription(m_backend);
    f.defaultRange = defaultRange(m_field, *m_sim);
    if (m_boundaryMoved) {  // the hand, or a scene's moving boundaries
        m_boundary = std::make_shared<BoundarySamples>(boundarySamples(*m_sim));
        m_boundaryMoved = false;
    }
    f.boundary = m_boundary;
    f.walls = m_walls;
    f.poses = boundaryPoses(*m_sim);
    if (m_hand >= 0) {
        const std::vector<Surface> surfaces = m_sim->hostSurfaces();
        f.hasHand = true;
        worldBounds(surfaces[m_hand], f.hand.min, f.hand.max);  // where the hand is now
        const Vec3 half = 0.5f * (f.hand.max - f.hand.min);
        const Vec3 margin = half + Vec3{1, 1, 1} * m_scene.fluid.spacing;
        f.handLimits = Box{Vec3{-1e9f, -1e9f, -1e9f}, Vec3{1e9f, 1e9f, 1e9f}};
        for (size_t b = 0; b < m_scene.boundaries.size(); ++b) {
            const BoundaryDesc& d = m_scene.boundaries[b];
            if (int(b) != m_hand && d.type == BoundaryShape::Box && d.orientation == Orientation::Inside) {
                f.handLimits = Box{surfaces[b].min + margin, surfaces[b].max - margin};
                break;
            }
        }
    }
    std::lock_guard<std::mutex> lock(m_mutex);
    f.sequence = m_frame.sequence + 1;
    m_frame = std::move(f);
    m_frameTaken = false;
}

void SimulationThread::loop() {
    for (;;) {
        std::deque<Command> commands;
        bool playing = false;
        {
            std::unique_lock<std::mutex> lock(m_mutex);
            m_wake.wait(lock, [&] {
                return m_stop || !m_commands.empty() || m_playing || (m_dirty && m_frameTaken);
            });
            if (m_stop) return;
            commands.swap(m_commands);
        }
        bool stepOnce = false;
        for (size_t k = 0; k < commands.size(); ++k) {
            Command& c = commands[k];
            try {
                switch (c.kind) {
                    case Command::Kind::Play: {
                        std::lock_guard<std::mutex> lock(m_mutex);
                        m_playing = true;
                        break;
                    }
                    case Command::Kind::Pause: {
                        std::lock_guard<std::mutex> lock(m_mutex);
                        m_playing = false;
                        break;
                    }
                    case Command::Kind::Step:
                        stepOnce = true;
                        break;
                    case Command::Kind::Reset:
                        rebuild(m_scene, false);
                        break;
                    case Command::Kind::Load: {
                        SceneDesc s = loadScene(c.path);
                        rebuild(s, false);
                        m_scenePath = c.path;
                        std::lock_guard<std::mutex> lock(m_mutex);
                        m_status.scenePath = c.path;
                        m_field = s.output.color;
                        break;
                    }
                    case Command::Kind::Live: {
                        // Of several live edits queued (a slider dragged), the last one holds them all.
                        const bool later =
                            std::any_of(commands.begin() + long(k) + 1, commands.end(),
                                        [](const Command& n) { return n.kind == Command::Kind::Live; });
                        if (!later) rebuild(*c.scene, true);
                        break;
                    }
                    case Command::Kind::Restart:
                        rebuild(*c.scene, false);
                        break;
                    case Command::Kind::Hand: {
                        // Of several queued (a drag), the last holds.
                        const bool later =
                            std::any_of(commands.begin() + long(k) + 1, commands.end(),
                                        [](const Command& n) { return n.kind == Command::Kind::Hand; });
                        if (later || m_hand < 0) break;
                        Vec3 v = c.velocity;
                        if (m_scene.dimension == 2) v.y = 0;
                        m_sim->setBoundaryVelocity(m_hand, v);
                        m_handVelocity = v;
                        break;
                    }
                    case Command::Kind::Field: {
                        m_field = c.field;
                        std::lock_guard<std::mutex> lock(m_mutex);
                        m_dirty = true;
                        break;
                    }
                }
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(m_mutex);
                m_status.message = e.what();
            }
        }
        {
            std::lock_guard<std::mutex> lock(m_mutex);
            m_handled += long(commands.size());
            playing = m_playing;
        }
        m_idle.notify_all();
        if (playing || stepOnce) {
            try {
                m_sim->step();
                if (length2(m_handVelocity) > 0 || m_sim->boundariesMove()) m_boundaryMoved = true;
                const StepStats& s = m_sim->stats();
                const double now = wallSeconds();
                std::lock_guard<std::mutex> lock(m_mutex);
                m_status.step = m_sim->stepIndex();
                pushBounded(m_status.densityErrorMax, float(s.densityErrorMax));
                pushBounded(m_status.iterations, float(s.iterations));
                pushBounded(m_status.msStep, float(s.msStep));
                m_stepTimes.push_back(now);
                while (m_stepTimes.size() > 2 && now - m_stepTimes.front() > 1.0) m_stepTimes.pop_front();
                const double span = m_stepTimes.back() - m_stepTimes.front();
                m_status.stepsPerSecond = span > 0 ? double(m_stepTimes.size() - 1) / span : 0;
                m_dirty = true;
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(m_mutex);
                m_playing = false;
                m_status.message =
                    fmt("paused at t = %.4f s: ", m_sim->time()) + e.what() + " (Reset restarts)";
            }
        }
        bool due = false;
        {
            std::lock_guard<std::mutex> lock(m_mutex);
            due = m_dirty && m_frameTaken;
            if (due) m_dirty = false;
        }
        if (due) publish();
    }
}

void SimulationThread::findHand() {
    m_hand = -1;
    m_handVelocity = Vec3{};
    for (size_t b = 0; b < m_scene.boundaries.size(); ++b)
        if (m_scene.boundaries[b].name == "hand") m_hand = int(b);
}

// [SECTION] the front end ---------------------------------------------------------------------

InteractiveFrontEnd::InteractiveFrontEnd(SimulationThread& session, const InteractiveOptions& options,
                                         int width, int height)
    : m_session(session), m_options(options) {
    m_renderer = std::make_unique<render::Renderer>(width, height);
    m_panel = std::make_unique<render::Panel>(height >= 1400 ? 2.f : 1.f);
    m_session.latest(m_frame);
    m_out = options.outDir.empty() ? (fs::path("out") / m_frame.scene.name / "interactive").string()
                                   : options.outDir;
    std::string presets = options.presetDir;
    if (presets.empty())
        presets = fs::is_directory("assets/scenes") ? "assets/scenes"
                                                    : fs::path(options.scenePath).parent_path().string();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(presets.empty() ? "." : presets, ec))
        if (e.path().extension() == ".json") m_presets.push_back(e.path().string());
    std::sort(m_presets.begin(), m_presets.end());
}

InteractiveFrontEnd::~InteractiveFrontEnd() { stopRecording(); }

void InteractiveFrontEnd::resize(int width, int height) {
    if (width == m_renderer->width() && height == m_renderer->height()) return;
    stopRecording();  // a video has one size
    m_renderer = std::make_unique<render::Renderer>(width, height);
    m_boundaryGeneration = 0;
    m_wallsShown = nullptr;
}

std::string InteractiveFrontEnd::nextName(const std::string& stem, const std::string& ext) {
    fs::create_directories(m_out);
    for (long k = 1;; ++k) {
        const fs::path p = fs::path(m_out) / (stem + numbered("_%04ld", k) + ext);
        if (!fs::exists(p) && !fs::exists(p.string() + ".mp4")) return p.string();
    }
}

void InteractiveFrontEnd::stopRecording() {
    if (!m_recording) return;
    m_recording = false;
    if (m_video) m_video->finish();
    m_video.reset();
    m_note = numbered("recorded %ld frames into ", m_recorded) + m_recordDir +
             (render::VideoWriter::available() ? " and " + m_recordDir + ".mp4" : "");
}

// The cursor's point in the plane through the hand's centre facing the camera; the hand heads for
// it at (distance / kHandResponse), at most kHandMaxSpeed, its centre kept inside the tank.
void InteractiveFrontEnd::dragHand(float px, float py) {
    if (!m_frame.hasHand) return;
    const int w = m_renderer->width(), h = m_renderer->height();
    const render::Camera c = render::Camera::orbit(m_view.camera, float(w) / float(h));
    const Vec3 f = (c.target - c.eye) / length(c.target - c.eye);
    const Vec3 s = cross(f, c.up) / length(cross(f, c.up));
    const Vec3 u = cross(s, f);
    const float t = std::tan(0.5f * c.fovY);
    const float ndcX = (px + 0.5f) / w * 2.f - 1.f, ndcY = 1.f - (py + 0.5f) / h * 2.f;
    const Vec3 ray = f + s * (ndcX * t * c.aspect) + u * (ndcY * t);
    const Vec3 centre = 0.5f * (m_frame.hand.min + m_frame.hand.max);
    const float along = dot(ray, f);
    if (along <= 1e-6f) return;
    Vec3 target = c.eye + ray * (dot(centre - c.eye, f) / along);
    const Box& lim = m_frame.handLimits;
    target = Vec3{std::clamp(target.x, lim.min.x, std::max(lim.min.x, lim.max.x)),
                  std::clamp(target.y, lim.min.y, std::max(lim.min.y, lim.max.y)),
                  std::clamp(target.z, lim.min.z, std::max(lim.min.z, lim.max.z))};
    Vec3 v = (target - centre) / kHandResponse;
    const float speed = length(v);
    if (speed > kHandMaxSpeed) v = v * (kHandMaxSpeed / speed);
    m_session.setHandVelocity(v);
}

void InteractiveFrontEnd::act(const render::PanelActions& a) {
    if (a.play) m_session.play(true);
    if (a.pause) m_session.play(false);
    if (a.step) m_session.stepOnce();
    if (a.reset) m_session.reset();
    if (a.restart)
        m_session.applyRestart(*a.restart);
    else if (a.live)
        m_session.applyLive(*a.live);
    if (a.loadScene) {
        m_session.load(*a.loadScene);
        m_viewFromScene = true;
        m_viewAfter = m_frame.generation;
    }
    if (a.fieldChanged) {
        m_session.setField(m_view.field);
        m_rangeFromField = true;
    }
    if (a.handCursor) dragHand(a.handCursor->first, a.handCursor->second);
    if (a.handReleased) m_session.setHandVelocity(Vec3{});
    if (a.screenshot) m_screenshot = true;
    if (a.toggleRecording) {
        if (m_recording) {
            stopRecording();
        } else {
            m_recordDir = nextName("recording", "");
            fs::create_directories(m_recordDir);
            m_recorded = 0;
            if (render::VideoWriter::available())
                m_video = std::make_unique<render::VideoWriter>(m_recordDir + ".mp4", m_renderer->width(),
                                                                m_renderer->height(), 30);
            m_recording = true;
            m_note.clear();
        }
    }
}

void InteractiveFrontEnd::frame(double seconds) {
    const uint64_t before = m_frame.sequence;
    m_session.latest(m_frame);
    const bool fresh = m_frame.sequence != before;
    if (m_frame.boundary &&
        (m_frame.generation != m_boundaryGeneration || m_frame.boundary.get() != m_boundaryShown)) {
        m_renderer->setBoundary(m_frame.boundary->x, m_frame.boundary->normal, m_frame.boundary->boundaryId,
                                m_frame.boundary->radius);
        m_boundaryGeneration = m_frame.generation;
        m_boundaryShown = m_frame.boundary.get();  // a moving hand: new samples
    }
    if (m_frame.walls && m_frame.walls.get() != m_wallsShown) {  // a new simulation: its triangles
        m_renderer->setWalls(*m_frame.walls);
        m_wallsShown = m_frame.walls.get();
    }
    m_renderer->setWallPoses(m_frame.poses);  // every frame: where the boundaries are now
    if (m_viewFromScene && m_frame.generation > m_viewAfter) {
        // A scene loaded (or the first): its camera, colour field and the field's range.
        m_view.camera = m_frame.scene.camera;
        m_view.render = m_frame.scene.render;
        m_view.field = m_frame.field;
        m_view.rangeMin = m_frame.defaultRange.lo;
        m_view.rangeMax = m_frame.defaultRange.hi;
        m_viewFromScene = false;
    }
    if (m_rangeFromField && m_frame.field == m_view.field) {
        m_view.rangeMin = m_frame.defaultRange.lo;
        m_view.rangeMax = m_frame.defaultRange.hi;
        m_rangeFromField = false;
    }
    // The frame rate over about the last ten frames (the mean interval, not the mean of rates).
    if (seconds > 0) {
        m_frameSeconds = m_frameSeconds > 0 ? 0.9 * m_frameSeconds + 0.1 * seconds : seconds;
        m_fps = 1 / m_frameSeconds;
    }

    m_renderer->setPackedFluid(m_frame.packed, m_frame.radius);
    const int w = m_renderer->width(), h = m_renderer->height();
    const render::Camera camera = render::Camera::orbit(m_view.camera, float(w) / float(h));
    render::FrameStyle style;
    style.field = m_frame.field;
    style.rangeMin = m_view.rangeMin;
    style.rangeMax = m_view.rangeMax;
    style.barTitle =
        std::string(enumName(m_frame.field)) + " [" + render::colorFieldUnit(m_frame.field) + "]";
    applySceneLook(style, m_frame.scene, m_view.render);
    m_renderer->draw(camera, style);
    if (m_screenshot || (m_recording && fresh)) {
        const render::Image img = m_renderer->readColor();  // the picture, without the panel
        if (m_screenshot) {
            const std::string path = nextName("screenshot", ".png");
            render::writePng(path, img);
            m_note = "saved " + path;
            m_screenshot = false;
        }
        if (m_recording && fresh) {
            render::writePng((fs::path(m_recordDir) / numbered("frame_%06ld.png", m_recorded)).string(), img);
            if (m_video) m_video->add(img);
            ++m_recorded;
        }
    }

    const SessionStatus s = m_session.status();
    render::PanelStatus ps;
    ps.scene = &m_frame.scene;
    ps.generation = m_frame.generation;
    ps.playing = s.playing;
    ps.time = m_frame.time;
    ps.step = m_frame.step;
    ps.fluidCount = m_frame.fluidCount;
    ps.boundaryCount = m_frame.boundaryCount;
    ps.method = m_frame.method;
    ps.device = m_frame.device;
    ps.densityErrorMax = s.densityErrorMax;
    ps.iterations = s.iterations;
    ps.msStep = s.msStep;
    ps.viewFps = m_fps;
    ps.stepsPerSecond = s.stepsPerSecond;
    ps.message = s.message.empty() ? m_note : s.message + (m_note.empty() ? "" : "\n" + m_note);
    ps.scenePath = s.scenePath;
    ps.presets = m_presets;
    ps.recording = m_recording;
    ps.recordedFrames = m_recorded;
    ps.hasHand = m_frame.hasHand;
    m_renderer->bindFramebuffer();
    const render::PanelActions actions = m_panel->frame(w, h, float(seconds), ps, m_view);
    ++m_frames;
    try {
        act(actions);
    } catch (const std::exception& e) {
        m_note = e.what();
    }
}

// [SECTION] what view and serve share --------------------------------------------------------

void parseFrontEndArgs(int argc, char** argv, FrontEndOptions& o,
                       const std::function<bool(const std::string& flag, Args& args)>& own) {
    Args args(argc, argv, 2);
    while (!args.done()) {
        const std::string a = args.next();
        try {
            if (a == "--backend")
                o.session.backend = args.value(a);
            else if (a == "--set")
                o.session.overrides.push_back(args.value(a));
            else if (a == "--out")
                o.session.outDir = args.value(a);
            else if (a == "--size")
                std::tie(o.width, o.height) = parseSize(a, args.value(a), 64);
            else if (a == "--paused")
                o.paused = true;
            else if (a == "--frames")
                o.frames = args.integer(a, 1);
            else if (a == "--report")
                o.report = args.value(a);
            else if (a == "--script")
                o.script = args.value(a);
            else if (!a.empty() && a[0] == '-') {
                if (!own(a, args)) throw UsageError("unknown option '" + a + "'");
            } else {
                if (!o.session.scenePath.empty()) throw UsageError("one scene at a time");
                o.session.scenePath = a;
            }
        } catch (const UsageError&) {
            throw;
        } catch (const Error& e) {
            throw UsageError(e.what());
        }
    }
    if (o.session.scenePath.empty()) throw UsageError("missing SCENE");
}

render::InputEvent parseInputEvent(const Json& j, int width, int height, const std::string& where) {
    using T = render::InputEvent::Type;
    if (!j.is_object()) throw Error(where + ": expected an object");
    if (!j.contains("type") || !j["type"].is_string()) throw Error(where + "/type: expected a string");
    static const std::pair<const char*, T> kTypes[] = {{"mousemove", T::MouseMove},
                                                       {"mousedown", T::MouseDown},
                                                       {"mouseup", T::MouseUp},
                                                       {"wheel", T::Wheel},
                                                       {"keydown", T::KeyDown},
                                                       {"keyup", T::KeyUp},
                                                       {"char", T::Char}};
    render::InputEvent e;
    const std::string type = j["type"].get<std::string>();
    bool known = false;
    for (const auto& [name, t] : kTypes)
        if (type == name) {
            e.type = t;
            known = true;
        }
    if (!known) throw Error(where + "/type: unknown event '" + type.substr(0, 40) + "'");
    auto number = [&](const char* key, double lo, double hi) {
        if (!j.contains(key) || !j[key].is_number()) throw Error(where + "/" + key + ": expected a number");
        const double v = j[key].get<double>();
        if (!std::isfinite(v) || v < lo || v > hi)
            throw Error(where + "/" + key + ": must be in [" + fmt("%g", lo) + ", " + fmt("%g", hi) + "]");
        return v;
    };
    const bool mouse =
        e.type == T::MouseMove || e.type == T::MouseDown || e.type == T::MouseUp || e.type == T::Wheel;
    if (mouse) {
        e.x = float(number("x", 0, width));
        e.y = float(number("y", 0, height));
    }
    if (e.type == T::MouseDown || e.type == T::MouseUp) e.button = int(number("button", 0, 2));
    if (e.type == T::Wheel) e.wheel = float(number("delta", -100, 100));
    if (e.type == T::KeyDown || e.type == T::KeyUp) {
        if (!j.contains("key") || !j["key"].is_string()) throw Error(where + "/key: expected a string");
        const std::string key = j["key"].get<std::string>();
        const std::optional<render::PanelKey> k = render::panelKeyFromName(key);
        if (!k) throw Error(where + "/key: not a key the panel uses: '" + key.substr(0, 20) + "'");
        e.key = *k;
    }
    if (e.type == T::Char) {
        if (!j.contains("char") || !j["char"].is_string()) throw Error(where + "/char: expected a string");
        const std::string c = j["char"].get<std::string>();
        // One UTF-8 encoded code point.
        const unsigned char b0 = c.empty() ? 0 : c[0];
        const size_t n = b0 < 0x80 ? 1 : (b0 >> 5) == 6 ? 2 : (b0 >> 4) == 14 ? 3 : (b0 >> 3) == 30 ? 4 : 0;
        if (c.empty() || n == 0 || c.size() != n) throw Error(where + "/char: expected one character");
        unsigned cp = n == 1 ? b0 : b0 & (0x7F >> n);
        for (size_t i = 1; i < n; ++i) {
            if ((static_cast<unsigned char>(c[i]) >> 6) != 2) throw Error(where + "/char: not UTF-8");
            cp = (cp << 6) | (static_cast<unsigned char>(c[i]) & 0x3F);
        }
        if (cp < 0x20 || cp >= 0x110000) throw Error(where + "/char: not a printable character");
        e.codepoint = cp;
    }
    return e;
}

std::vector<ScriptStep> readScript(const std::string& path, int width, int height) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot read the script");
    Json j;
    try {
        j = Json::parse(in);
    } catch (const std::exception& e) {
        throw Error(path + ": not JSON: " + e.what());
    }
    if (!j.is_array()) throw Error(path + ": expected an array of steps");
    std::vector<ScriptStep> steps;
    for (size_t i = 0; i < j.size(); ++i) {
        const std::string where = path + ": /" + std::to_string(i);
        const Json& s = j[i];
        if (!s.is_object()) throw Error(where + ": expected an object");
        ScriptStep step;
        if (!s.contains("frame") || !s["frame"].is_number_integer() || s["frame"].get<long>() < 0)
            throw Error(where + "/frame: expected a frame number >= 0");
        step.frame = s["frame"].get<long>();
        int actions = 0;
        for (auto it = s.begin(); it != s.end(); ++it) {
            const std::string& k = it.key();
            if (k == "frame") continue;
            if (k == "click") {
                if (!it->is_string()) throw Error(where + "/click: expected a widget name");
                step.click = it->get<std::string>();
                ++actions;
            } else if (k == "at") {
                if (!it->is_number() || it->get<double>() < 0 || it->get<double>() > 1)
                    throw Error(where + "/at: expected a fraction in [0, 1]");
                step.at = it->get<float>();
            } else if (k == "event") {
                step.events.push_back(parseInputEvent(*it, width, height, where + "/event"));
                ++actions;
            } else if (k == "key") {
                const Json down = {{"type", "keydown"}, {"key", *it}};
                step.events.push_back(parseInputEvent(down, width, height, where));
                Json up = down;
                up["type"] = "keyup";
                step.events.push_back(parseInputEvent(up, width, height, where));
                ++actions;
            } else if (k == "text") {
                if (!it->is_string()) throw Error(where + "/text: expected a string");
                for (char c : it->get<std::string>())
                    step.events.push_back(parseInputEvent({{"type", "char"}, {"char", std::string(1, c)}},
                                                          width, height, where + "/text"));
                ++actions;
            } else {
                throw Error(where + ": unknown key '" + k +
                            "' (expected frame, click, at, event, key or text)");
            }
        }
        if (actions != 1) throw Error(where + ": expected one of click, event, key or text");
        steps.push_back(std::move(step));
    }
    return steps;
}

void playScript(const std::vector<ScriptStep>& script, long frame, InteractiveFrontEnd& view) {
    for (const ScriptStep& s : script) {
        if (s.frame != frame) continue;
        for (const render::InputEvent& e : s.events) view.input(e);
        if (s.click.empty()) continue;
        const auto& widgets = view.panel().widgets();
        const auto it = widgets.find(s.click);
        if (it == widgets.end()) {
            std::fprintf(stderr, "orilla: script: frame %ld: no widget '%s' on the panel now\n", frame,
                         s.click.c_str());
            continue;
        }
        render::InputEvent e;
        e.x = it->second.x0 + s.at * (it->second.x1 - it->second.x0);
        e.y = 0.5f * (it->second.y0 + it->second.y1);
        e.type = render::InputEvent::Type::MouseMove;
        view.input(e);
        e.type = render::InputEvent::Type::MouseDown;
        view.input(e);
        e.type = render::InputEvent::Type::MouseUp;
        view.input(e);
    }
}

Json sessionReport(const InteractiveFrontEnd& view, const SimulationThread& sim, const std::string& gl) {
    const SimFrame& f = view.shown();
    const SessionStatus s = sim.status();
    Json j;
    j["frames"] = view.framesDrawn();
    j["frames_per_second"] = view.framesPerSecond();
    j["steps_per_second"] = s.stepsPerSecond;
    j["ms_step"] = s.msStep.empty() ? 0.0 : double(s.msStep.back());
    j["fluid_particles"] = f.fluidCount;
    j["playing"] = s.playing;
    j["time"] = f.time;
    j["step"] = f.step;
    j["simulation_step"] = s.step;
    j["generation"] = f.generation;
    j["scene_path"] = s.scenePath;
    j["message"] = s.message;
    j["gl"] = gl;
    j["size"] = {view.width(), view.height()};
    const CameraDesc& c = view.view().camera;
    j["camera"] = {{"target", {c.target.x, c.target.y, c.target.z}},
                   {"distance", c.distance},
                   {"azimuth", c.azimuth},
                   {"elevation", c.elevation},
                   {"fov", c.fov}};
    j["color"] = enumName(view.view().field);
    j["range"] = {view.view().rangeMin, view.view().rangeMax};
    j["params"] = writeObject(sceneParamTable(), &f.scene);
    Json w = Json::object();
    for (const auto& [name, r] : view.panel().widgets()) w[name] = {r.x0, r.y0, r.x1, r.y1};
    j["widgets"] = w;
    return j;
}

}  // namespace orilla::app
