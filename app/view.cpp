#include "app/view.h"

#include <cstdio>
#include <cstdlib>
#include <string>

#include "app/interactive.h"
#include "app/interrupt.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"

#if defined(ORILLA_WITH_GLFW)
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#endif

namespace orilla::app {

#if defined(ORILLA_WITH_GLFW)

namespace {

std::string g_glfwError;

// The window's callbacks turn GLFW input into the panel's events, in framebuffer pixels.
struct WindowInput {
    InteractiveFrontEnd* view = nullptr;
    double scaleX = 1, scaleY = 1;  // framebuffer pixels per window coordinate (HiDPI)
    double x = 0, y = 0;
};

std::optional<render::PanelKey> keyOf(int key) {
    using K = render::PanelKey;
    switch (key) {
        case GLFW_KEY_TAB:
            return K::Tab;
        case GLFW_KEY_LEFT:
            return K::Left;
        case GLFW_KEY_RIGHT:
            return K::Right;
        case GLFW_KEY_UP:
            return K::Up;
        case GLFW_KEY_DOWN:
            return K::Down;
        case GLFW_KEY_PAGE_UP:
            return K::PageUp;
        case GLFW_KEY_PAGE_DOWN:
            return K::PageDown;
        case GLFW_KEY_HOME:
            return K::Home;
        case GLFW_KEY_END:
            return K::End;
        case GLFW_KEY_INSERT:
            return K::Insert;
        case GLFW_KEY_DELETE:
            return K::Delete;
        case GLFW_KEY_BACKSPACE:
            return K::Backspace;
        case GLFW_KEY_SPACE:
            return K::Space;
        case GLFW_KEY_ENTER:
            return K::Enter;
        case GLFW_KEY_ESCAPE:
            return K::Escape;
        case GLFW_KEY_KP_ENTER:
            return K::KeypadEnter;
        case GLFW_KEY_A:
            return K::A;
        case GLFW_KEY_C:
            return K::C;
        case GLFW_KEY_V:
            return K::V;
        case GLFW_KEY_X:
            return K::X;
        case GLFW_KEY_Y:
            return K::Y;
        case GLFW_KEY_Z:
            return K::Z;
        case GLFW_KEY_LEFT_CONTROL:
        case GLFW_KEY_RIGHT_CONTROL:
            return K::Ctrl;
        case GLFW_KEY_LEFT_SHIFT:
        case GLFW_KEY_RIGHT_SHIFT:
            return K::Shift;
        case GLFW_KEY_LEFT_ALT:
        case GLFW_KEY_RIGHT_ALT:
            return K::Alt;
        default:
            return std::nullopt;
    }
}

WindowInput& inputOf(GLFWwindow* w) { return *static_cast<WindowInput*>(glfwGetWindowUserPointer(w)); }

void installCallbacks(GLFWwindow* window) {
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
        WindowInput& in = inputOf(w);
        in.x = x * in.scaleX;
        in.y = y * in.scaleY;
        render::InputEvent e;
        e.x = float(in.x);
        e.y = float(in.y);
        if (in.view) in.view->input(e);
    });
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        WindowInput& in = inputOf(w);
        const int b = button == GLFW_MOUSE_BUTTON_LEFT     ? 0
                      : button == GLFW_MOUSE_BUTTON_RIGHT  ? 1
                      : button == GLFW_MOUSE_BUTTON_MIDDLE ? 2
                                                           : -1;
        if (b < 0 || !in.view) return;
        render::InputEvent e;
        e.type =
            action == GLFW_PRESS ? render::InputEvent::Type::MouseDown : render::InputEvent::Type::MouseUp;
        e.x = float(in.x);
        e.y = float(in.y);
        e.button = b;
        in.view->input(e);
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) {
        WindowInput& in = inputOf(w);
        render::InputEvent e;
        e.type = render::InputEvent::Type::Wheel;
        e.x = float(in.x);
        e.y = float(in.y);
        e.wheel = float(dy);
        if (in.view) in.view->input(e);
    });
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        WindowInput& in = inputOf(w);
        const std::optional<render::PanelKey> k = keyOf(key);
        if (!k || !in.view || action == GLFW_REPEAT) return;
        render::InputEvent e;
        e.type = action == GLFW_PRESS ? render::InputEvent::Type::KeyDown : render::InputEvent::Type::KeyUp;
        e.key = *k;
        in.view->input(e);
    });
    glfwSetCharCallback(window, [](GLFWwindow* w, unsigned codepoint) {
        WindowInput& in = inputOf(w);
        render::InputEvent e;
        e.type = render::InputEvent::Type::Char;
        e.codepoint = codepoint;
        if (in.view) in.view->input(e);
    });
}

}  // namespace

int viewCommand(int argc, char** argv) {
    FrontEndOptions o;
    parseFrontEndArgs(argc, argv, o, [](const std::string&, Args&) { return false; });
    std::vector<ScriptStep> script;
    if (!o.script.empty()) script = readScript(o.script, o.width, o.height);
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland))
        throw Error(
            "no display (DISPLAY is not set): on a machine without one, run `orilla serve SCENE` and "
            "open its page, through an SSH tunnel from a remote machine (README, \"Interactive\")");
    glfwSetErrorCallback([](int, const char* what) { g_glfwError = what; });
    if (!glfwInit())
        throw Error(std::string("cannot open the display ") + (display ? display : wayland) + ": " +
                    g_glfwError);
    struct Terminate {
        ~Terminate() { glfwTerminate(); }
    } terminate;
    // The simulation loads (and may fail on input) before the window opens.
    SimulationThread sim(o.session, !o.paused);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(o.width, o.height, ("orilla view: " + o.session.scenePath).c_str(),
                                          nullptr, nullptr);
    if (!window) throw Error("cannot open a window with OpenGL 4.3 core: " + g_glfwError);
    glfwMakeContextCurrent(window);
    // Vertical sync paces the window; the simulation steps on its own thread meanwhile.
    glfwSwapInterval(1);
    const std::string gl = render::glDescription();
    int fbw = 0, fbh = 0;
    glfwGetFramebufferSize(window, &fbw, &fbh);
    WindowInput input;
    glfwSetWindowUserPointer(window, &input);
    installCallbacks(window);
    int exitCode = 0;
    {
        InteractiveFrontEnd view(sim, o.session, std::max(fbw, 64), std::max(fbh, 64));
        input.view = &view;
        double last = wallSeconds();
        for (long frame = 0; !glfwWindowShouldClose(window); ++frame) {
            if (interrupted()) {
                exitCode = kInterruptedExit;
                break;
            }
            if (o.frames > 0 && frame >= o.frames) break;
            glfwPollEvents();
            int ww = 0, wh = 0;
            glfwGetWindowSize(window, &ww, &wh);
            glfwGetFramebufferSize(window, &fbw, &fbh);
            if (ww > 0 && wh > 0) {
                input.scaleX = double(fbw) / ww;
                input.scaleY = double(fbh) / wh;
            }
            if (fbw >= 64 && fbh >= 64) view.resize(fbw, fbh);
            playScript(script, frame, view);
            const double now = wallSeconds();
            view.frame(now - last);
            last = now;
            render::blitToWindow(view.renderer().framebuffer(), view.width(), view.height());
            glfwSwapBuffers(window);
        }
        if (!o.report.empty()) writeFileAtomic(o.report, sessionReport(view, sim, gl).dump(2) + "\n");
        input.view = nullptr;
    }
    glfwDestroyWindow(window);
    return exitCode;
}

#else

int viewCommand(int argc, char** argv) {
    FrontEndOptions o;
    parseFrontEndArgs(argc, argv, o, [](const std::string&, Args&) { return false; });
    throw Error(
        "this orilla was built without GLFW (libglfw3-dev): no window; `orilla serve SCENE` shows the "
        "same panel in a browser");
}

#endif

}  // namespace orilla::app
