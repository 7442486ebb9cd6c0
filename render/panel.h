// The interactive control panel (Dear ImGui): play / pause / step / reset, the scene picker, the
// parameters of the scene generated from the parameter table (sim/params.h: group, label, range,
// unit, and how a change applies: live, on reset or to the view), the colour field and range,
// camera orbit / pan / zoom with the mouse, live plots, screenshot and recording. It draws over
// the bound framebuffer and returns what the user asked for; the session (app/interactive.h)
// carries it out. Input arrives as InputEvent from any front end (a GLFW window, a browser page,
// a test script): the platform shim is ours, so all of them drive the same panel.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "render/image.h"
#include "sim/scene.h"

struct ImGuiContext;

namespace orilla::render {

// The keys the panel reacts to (text editing, navigation); the order is ImGuiKey_'s (1.86).
enum class PanelKey {
    Tab,
    Left,
    Right,
    Up,
    Down,
    PageUp,
    PageDown,
    Home,
    End,
    Insert,
    Delete,
    Backspace,
    Space,
    Enter,
    Escape,
    KeypadEnter,
    A,
    C,
    V,
    X,
    Y,
    Z,
    Ctrl,
    Shift,
    Alt,
    Count
};
// By the browser's KeyboardEvent.key names ("ArrowLeft", "Enter", "a", "Control"...).
std::optional<PanelKey> panelKeyFromName(const std::string& name);

// One input event in frame pixels (origin top left, y down).
struct InputEvent {
    enum class Type { MouseMove, MouseDown, MouseUp, Wheel, KeyDown, KeyUp, Char };
    Type type = Type::MouseMove;
    float x = 0, y = 0;  // the pointer (every mouse event carries it)
    int button = 0;      // 0 left, 1 right, 2 middle
    float wheel = 0;     // notches; > 0 away from the user (zooms in)
    PanelKey key = PanelKey::Count;
    unsigned codepoint = 0;  // Char: a Unicode code point
};

// What the session shows the panel for one frame.
struct PanelStatus {
    const SceneDesc* scene = nullptr;  // the running simulation's parameters
    uint64_t generation = 0;           // changes whenever the simulation is rebuilt
    bool playing = false;
    double time = 0;
    long step = 0;
    int fluidCount = 0, boundaryCount = 0;
    std::string method, device;
    // The last steps, oldest first.
    std::vector<float> densityErrorMax, iterations, msStep;
    double viewFps = 0, stepsPerSecond = 0;
    std::string message;  // the last note or error of the session
    std::string scenePath;
    std::vector<std::string> presets;  // scene files the picker offers
    bool recording = false;
    long recordedFrames = 0;
    bool hasHand = false;  // the scene has a boundary named "hand" (app/interactive.h)
};

// What the picture shows (the panel's View entries and the mouse gestures edit it).
struct ViewSettings {
    CameraDesc camera;
    RenderDesc render;  // the look (render.* of the parameter table)
    ColorField field = ColorField::Velocity;
    float rangeMin = 0, rangeMax = 1;
    bool dragHand = false;  // Hand mode: the left drag moves the hand instead of the camera
};

struct PanelActions {
    bool play = false, pause = false, step = false, reset = false;
    bool screenshot = false, toggleRecording = false;
    bool fieldChanged = false;  // view.field changed: the range goes back to the field's default
    std::optional<std::string> loadScene;
    std::optional<SceneDesc> live;     // live parameters changed: rebuild, the state carried over
    std::optional<SceneDesc> restart;  // on-reset parameters changed: restart with them
    // Hand mode: the cursor while the left button drags the hand (every frame of the drag), and
    // its release.
    std::optional<std::pair<float, float>> handCursor;
    bool handReleased = false;
};

// A widget's rectangle in the last frame, in frame pixels: scripts and tests find buttons and
// parameters by name (a button's label, a parameter's key, a section's title).
struct WidgetRect {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// What the window front end needs of GL: the offscreen frame copied onto the window (the default
// framebuffer), and the current context's renderer and version.
void blitToWindow(unsigned framebuffer, int width, int height);
std::string glDescription();
// A frame as JPEG (stb_image_write), for the served page.
std::vector<unsigned char> encodeJpeg(const Image& image, int quality);

class Panel {
public:
    static bool available();      // built with ImGui
    explicit Panel(float scale);  // needs a current GL context; throws Error without ImGui
    ~Panel();
    Panel(const Panel&) = delete;
    Panel& operator=(const Panel&) = delete;

    void input(const InputEvent& e);  // queued; frame() consumes it
    // Lays out and draws the panel into the bound framebuffer of width x height. Mouse gestures
    // outside the panel orbit (left), pan (right or middle) and zoom (wheel) view.camera.
    PanelActions frame(int width, int height, float seconds, const PanelStatus& status, ViewSettings& view);
    const std::map<std::string, WidgetRect>& widgets() const { return m_widgets; }
    bool inputPending() const { return !m_queue.empty(); }
    float width() const;  // the panel window's width in pixels (the view is beside it)

private:
    void feedInput();
    void cameraGestures(ViewSettings& view, int height, PanelActions& actions);
    void layout(const PanelStatus& status, ViewSettings& view, PanelActions& actions);
    void parameters(ViewSettings& view, PanelActions& actions);
    void remember(const std::string& name, bool valueOnly = false);

    ImGuiContext* m_context = nullptr;
    float m_scale = 1;
    std::deque<InputEvent> m_queue;
    std::map<std::string, WidgetRect> m_widgets;
    SceneDesc m_edit;  // the parameters being edited (a copy of the running simulation's)
    uint64_t m_generation = ~uint64_t(0);
    std::string m_pathText;  // the scene picker's path field
    std::string m_error;     // a value the table rejected
    // Camera drag state (outside the panel).
    int m_dragButton = -1;
    float m_lastX = 0, m_lastY = 0;
    bool m_first = true;
    float m_panelWidth = 0;
};

}  // namespace orilla::render
