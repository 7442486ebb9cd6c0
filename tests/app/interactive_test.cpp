// The interactive session (app/interactive.h) and its panel (render/panel.h), headless through EGL:
// the panel is the parameter table's, and input events (the same a window, a browser page or a
// script sends) clicked on its widgets change the simulation: pause, a live parameter (the state
// carried over), an on-reset one (the simulation restarts), the camera gestures.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "app/interactive.h"
#include "render/camera.h"
#include "render/egl_context.h"
#include "render/image.h"
#include "sim/params.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;
using namespace orilla::app;
using render::InputEvent;

namespace {

struct Session {
    std::unique_ptr<render::EglContext> gl = std::make_unique<render::EglContext>();
    InteractiveOptions options;
    std::unique_ptr<SimulationThread> sim;
    std::unique_ptr<InteractiveFrontEnd> view;

    explicit Session(bool playing, const std::string& scene = "hydrostatic",
                     std::vector<std::string> overrides = {}) {
        options.scenePath = test::presetPath(scene);
        options.overrides = std::move(overrides);
        options.backend = "cpu";
        options.outDir = test::tempDir("interactive_" + scene);
        sim = std::make_unique<SimulationThread>(options, playing);
        view = std::make_unique<InteractiveFrontEnd>(*sim, options, 960, 720);
        view->frame(1 / 60.0);
        view->frame(1 / 60.0);
    }

    // Frames until the queued input is consumed and the simulation has handled what it caused.
    void pump() {
        for (int k = 0; k < 200 && view->inputPending(); ++k) view->frame(1 / 60.0);
        view->frame(1 / 60.0);  // the frame that reacts to the last event
        sim->settle();
    }
    // Frames until `ready` holds for the shown frame (the simulation publishes between steps).
    bool waitFor(const std::function<bool(const SimFrame&)>& ready) {
        for (int k = 0; k < 2000; ++k) {
            view->frame(1 / 60.0);
            if (ready(view->shown())) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        return false;
    }
    render::WidgetRect widget(const std::string& name) {
        const auto& w = view->panel().widgets();
        const auto it = w.find(name);
        EXPECT_NE(it, w.end()) << "no widget '" << name << "' on the panel";
        return it == w.end() ? render::WidgetRect{} : it->second;
    }
    // A left click at a fraction of a widget's width (a slider takes the value there).
    void click(const std::string& name, float fraction = 0.5f) {
        const render::WidgetRect r = widget(name);
        const float x = r.x0 + fraction * (r.x1 - r.x0), y = 0.5f * (r.y0 + r.y1);
        press(x, y, 0);
    }
    // In hand mode: press beside the panel, drag 300 px to the right until the hand has moved more
    // than `by` metres along x, and release (the camera looks at the x-z plane from -y).
    // Returns whether it moved so far.
    bool dragHandRight(float by) {
        const Box start = view->shown().hand;
        const float x = view->panel().width() + 100, y = 400;
        mouse(InputEvent::Type::MouseMove, x, y);
        mouse(InputEvent::Type::MouseDown, x, y);
        mouse(InputEvent::Type::MouseMove, x + 300, y);
        pump();
        const bool moved = waitFor([&](const SimFrame& f) { return f.hand.min.x > start.min.x + by; });
        mouse(InputEvent::Type::MouseUp, x + 300, y);
        pump();
        return moved;
    }
    // One mouse event at (x, y), queued.
    void mouse(InputEvent::Type type, float x, float y) {
        InputEvent e;
        e.type = type;
        e.x = x;
        e.y = y;
        view->input(e);
    }
    void press(float x, float y, int button) {
        InputEvent e;
        e.type = InputEvent::Type::MouseMove;
        e.x = x;
        e.y = y;
        view->input(e);
        e.type = InputEvent::Type::MouseDown;
        e.button = button;
        view->input(e);
        e.type = InputEvent::Type::MouseUp;
        view->input(e);
        pump();
    }
};

}  // namespace

TEST(InteractivePanel, ShowsTheTableEntriesOfTheOpenGroupsAndOnlyTheActiveMethods) {
    Session s(false);
    const auto& widgets = s.view->panel().widgets();
    int shown = 0;
    for (const ParamInfo& p : sceneParamTable().entries) {
        const bool listed = widgets.count(p.key) > 0;
        if (p.apply == ParamApply::Hidden) {
            EXPECT_FALSE(listed) << p.key;
        }
        if (p.group == "Solver" || p.group == "Boundary: Akinci 2012") {
            EXPECT_TRUE(listed) << p.key;
        }
        // hydrostatic.json uses akinci2012: the other methods' switches are not offered.
        if (p.key.rfind("boundary.perea_cordero.", 0) == 0 || p.key.rfind("boundary.oger2006.", 0) == 0) {
            EXPECT_FALSE(listed) << p.key;
        }
        shown += listed;
    }
    EXPECT_GT(shown, 10);
    for (const char* name : {"Play", "Step", "Reset", "Screenshot", "Record"})  // paused: Play, not Pause
        EXPECT_TRUE(widgets.count(name)) << name;
    EXPECT_FALSE(widgets.count("Pause"));
}

TEST(InteractivePanel, AClickOnPausePausesTheSimulationAndStepAdvancesOneStep) {
    Session s(true);
    ASSERT_TRUE(s.waitFor([](const SimFrame& f) { return f.step > 2; }));
    s.click("Pause");
    EXPECT_FALSE(s.sim->status().playing);
    ASSERT_TRUE(s.waitFor([&](const SimFrame&) { return s.view->panel().widgets().count("Play") > 0; }));
    // The step under way when the pause came finishes: wait until the view shows it.
    s.sim->settle();
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.step == s.sim->status().step; }));
    const long paused = s.view->shown().step;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    s.view->frame(1 / 60.0);
    EXPECT_EQ(s.view->shown().step, paused);  // nothing steps while paused
    s.click("Step");
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.step == paused + 1; }));
    s.click("Play");
    EXPECT_TRUE(s.sim->status().playing);
}

TEST(InteractivePanel, ALiveParameterKeepsTheStateAnOnResetOneRestarts) {
    Session s(false);
    s.click("Step");
    s.click("Step");
    ASSERT_TRUE(s.waitFor([](const SimFrame& f) { return f.step == 2; }));
    const double t = s.view->shown().time;
    const bool clamp = s.view->shown().scene.solver.clampNegativePressure;
    s.click("solver.clamp_negative_pressure");  // a checkbox: live
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.scene.solver.clampNegativePressure != clamp; }));
    EXPECT_EQ(s.view->shown().step, 2);  // carried over
    EXPECT_EQ(s.view->shown().time, t);

    s.click("Fluid");  // opens the section
    const float before = s.view->shown().scene.fluid.supportFactor;
    s.click("fluid.support_factor", 0.9f);  // a slider: on reset
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.scene.fluid.supportFactor != before; }))
        << s.sim->status().message;
    EXPECT_EQ(s.view->shown().step, 0);  // restarted
    EXPECT_GT(s.view->shown().scene.fluid.supportFactor, before);
    const ParamInfo* p = sceneParamTable().find("fluid.support_factor");
    EXPECT_LE(s.view->shown().scene.fluid.supportFactor, p->maxValue);
}

TEST(InteractivePanel, DragsOutsideThePanelOrbitAndTheWheelZooms) {
    Session s(false);
    const CameraDesc c0 = s.view->view().camera;
    const float x = s.view->panel().width() + 200, y = 300;
    s.mouse(InputEvent::Type::MouseMove, x, y);
    s.mouse(InputEvent::Type::MouseDown, x, y);
    for (int k = 1; k <= 5; ++k) s.mouse(InputEvent::Type::MouseMove, x + 20 * k, y);
    s.mouse(InputEvent::Type::MouseUp, x + 100, y);
    InputEvent e;
    e.type = InputEvent::Type::Wheel;
    e.x = x + 100;
    e.y = y;
    e.wheel = 2;
    s.view->input(e);
    s.pump();
    EXPECT_NE(s.view->view().camera.azimuth, c0.azimuth);
    EXPECT_EQ(s.view->view().camera.elevation, c0.elevation);  // a horizontal drag
    EXPECT_LT(s.view->view().camera.distance, c0.distance);
}

TEST(InteractivePanel, ScreenshotAndRecordingWriteFrames) {
    Session s(true);
    s.click("Screenshot");
    s.view->frame(1 / 60.0);
    EXPECT_TRUE(fs::exists(fs::path(s.options.outDir) / "screenshot_0001.png"));
    s.click("Record");
    ASSERT_TRUE(s.waitFor([&](const SimFrame&) {
        return fs::exists(fs::path(s.options.outDir) / "recording_0001" / "frame_000002.png");
    }));
    s.click("Stop recording");
    const render::Image img =
        render::readPng((fs::path(s.options.outDir) / "recording_0001" / "frame_000000.png").string());
    EXPECT_EQ(img.width, 960);
    EXPECT_EQ(img.height, 720);
}

TEST(InteractivePanel, InHandModeALeftDragMovesTheHandAndTheReleaseStopsIt) {
    Session s(true, "hand", {"dimension=2"});
    ASSERT_TRUE(s.view->shown().hasHand);
    s.click("Hand");
    ASSERT_TRUE(s.view->view().dragHand);
    const CameraDesc camera = s.view->view().camera;
    ASSERT_TRUE(s.dragHandRight(0.02f));
    s.sim->settle();
    const long stepAtRelease = s.view->shown().step;
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.step > stepAtRelease + 3; }));
    const Box stopped = s.view->shown().hand;
    ASSERT_TRUE(s.waitFor([&](const SimFrame& f) { return f.step > stepAtRelease + 10; }));
    EXPECT_EQ(s.view->shown().hand.min.x, stopped.min.x);      // released: it stays
    EXPECT_GE(s.view->shown().hand.min.z, 0.f);                // its centre is kept inside the tank
    EXPECT_EQ(s.view->view().camera.azimuth, camera.azimuth);  // the drag was the hand's
}

// The interactive view draws each boundary at its pose of the shown frame: the dragged hand, in
// its own colour, lies where its box projects, before and after it moved.
TEST(InteractivePanel, TheHandIsDrawnWhereItIsInEveryFrame) {
    // Seen face on, the hand right of the panel.
    Session s(true, "hand",
              {"dimension=2", "boundaries.1.color=[1,0,0]", "camera.azimuth=-90", "camera.elevation=0",
               "camera.target=[0.2,0,0.15]", "camera.distance=1.2"});
    ASSERT_TRUE(s.view->shown().hasHand);
    // The red pixels' mean x against the projection of the hand's centre (in the plane y = 0).
    auto check = [&](const char* when) {
        SCOPED_TRACE(when);
        const render::Image img = s.view->renderer().readColor();
        double sx = 0;
        long n = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = int(s.view->panel().width()); x < img.width; ++x) {
                const uint8_t* p = img.pixel(x, y);
                if (p[0] > 90 && p[1] < 70 && p[2] < 70) sx += x, ++n;
            }
        const Box& hand = s.view->shown().hand;
        const render::Camera cam =
            render::Camera::orbit(s.view->view().camera, float(img.width) / float(img.height));
        const Vec3 centre = makeVec3(0.5f * (hand.min.x + hand.max.x), 0.f, 0.5f * (hand.min.z + hand.max.z));
        const render::ScreenPoint p = render::project(cam, centre, img.width, img.height);
        EXPECT_GT(n, 300);
        EXPECT_NEAR(sx / std::max(1l, n), p.x, 3.0) << n << " red pixels";
        return p.x;
    };
    const float before = check("at the start");
    s.click("Hand");
    ASSERT_TRUE(s.dragHandRight(0.05f));
    s.view->frame(1 / 60.0);  // the frame of the shown state, without the release's panel change
    const float after = check("after the drag");
    EXPECT_GT(after, before + 20.f) << "the hand was drawn where it started";
}

// `orilla view` in a window on a virtual display (Xvfb, installed by scripts/test): it opens,
// renders, and a script of input events clicks Pause, a live parameter and Screenshot.
TEST(InteractiveView, AScriptedClickUnderXvfbPausesAndChangesAParameter) {
    ASSERT_EQ(std::system("command -v xvfb-run > /dev/null"), 0)
        << "xvfb-run is missing (Debian xvfb: scripts/test installs it)";
    const std::string dir = test::tempDir("view_xvfb");
    const std::string script = dir + "/script.json", report = dir + "/report.json";
    {
        std::ofstream s(script);
        s << R"([{"frame": 10, "click": "Pause"},
                 {"frame": 20, "click": "solver.clamp_negative_pressure"},
                 {"frame": 30, "click": "Screenshot"}])";
    }
    const SceneDesc scene = test::loadPreset("hydrostatic");
    std::string out;
    const int code =
        test::runOrilla("view " + test::presetPath("hydrostatic") + " --backend cpu --size 800x600 --out " +
                            dir + " --script " + script + " --frames 45 --report " + report,
                        &out, "xvfb-run -a -s '-screen 0 1024x768x24'");
    ASSERT_EQ(code, 0) << out;
    const Json r = Json::parse(test::readText(report));
    EXPECT_EQ(r["frames"].get<long>(), 45);
    EXPECT_FALSE(r["playing"].get<bool>()) << out;
    EXPECT_NE(r["params"]["solver"]["clamp_negative_pressure"].get<bool>(),
              scene.solver.clampNegativePressure);
    EXPECT_GT(r["step"].get<long>(), 0);  // it ran before the pause, and the live change kept the state
    const render::Image shot = render::readPng(dir + "/screenshot_0001.png");
    ASSERT_EQ(shot.width, 800);
    // Rendered, not blank: the fluid's colours differ from the background's.
    int distinct = 0;
    for (int y = 0; y < shot.height; y += 7)
        for (int x = 0; x < shot.width; x += 7)
            distinct += std::memcmp(shot.pixel(x, y), shot.pixel(0, 0), 3) != 0;
    EXPECT_GT(distinct, 100);
}

TEST(InteractiveView, WithoutADisplaySaysSoAndNamesServe) {
    std::string out;
    const int code =
        test::runOrilla("view " + test::presetPath("hydrostatic"), &out, "env -u DISPLAY -u WAYLAND_DISPLAY");
    EXPECT_EQ(code, 1) << out;
    EXPECT_NE(out.find("no display"), std::string::npos) << out;
    EXPECT_NE(out.find("orilla serve"), std::string::npos) << out;
}
