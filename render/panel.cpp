#include "render/panel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <stb/stb_image_write.h>

#include "render/gl.h"
#include "render/image.h"
#include "sim/core/error.h"
#include "sim/params.h"

#if defined(ORILLA_WITH_IMGUI)
#include <imgui.h>
#include <imgui_impl_opengl3.h>
#endif

namespace orilla::render {

std::optional<PanelKey> panelKeyFromName(const std::string& name) {
    static const std::pair<const char*, PanelKey> kNames[] = {
        {"Tab", PanelKey::Tab},
        {"ArrowLeft", PanelKey::Left},
        {"ArrowRight", PanelKey::Right},
        {"ArrowUp", PanelKey::Up},
        {"ArrowDown", PanelKey::Down},
        {"PageUp", PanelKey::PageUp},
        {"PageDown", PanelKey::PageDown},
        {"Home", PanelKey::Home},
        {"End", PanelKey::End},
        {"Insert", PanelKey::Insert},
        {"Delete", PanelKey::Delete},
        {"Backspace", PanelKey::Backspace},
        {" ", PanelKey::Space},
        {"Enter", PanelKey::Enter},
        {"Escape", PanelKey::Escape},
        {"a", PanelKey::A},
        {"c", PanelKey::C},
        {"v", PanelKey::V},
        {"x", PanelKey::X},
        {"y", PanelKey::Y},
        {"z", PanelKey::Z},
        {"Control", PanelKey::Ctrl},
        {"Shift", PanelKey::Shift},
        {"Alt", PanelKey::Alt},
    };
    for (const auto& [n, k] : kNames)
        if (name == n) return k;
    return std::nullopt;
}

void blitToWindow(unsigned framebuffer, int width, int height) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glViewport(0, 0, width, height);
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

std::string glDescription() {
    const auto text = [](GLenum e) {
        const GLubyte* s = glGetString(e);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
    };
    return text(GL_RENDERER) + " (" + text(GL_VERSION) + ")";
}

std::vector<unsigned char> encodeJpeg(const Image& image, int quality) {
    std::vector<unsigned char> out;
    const auto append = [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<unsigned char>*>(ctx);
        o->insert(o->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
    };
    if (!stbi_write_jpg_to_func(append, &out, image.width, image.height, 4, image.rgba.data(), quality))
        throw Error("JPEG encoding failed");
    return out;
}

#if defined(ORILLA_WITH_IMGUI)

bool Panel::available() { return true; }

namespace {

constexpr float kPi = 3.14159265358979f;

// A font with the Greek letters and the primes of the table's labels (θ_min, ρ0, P′); ImGui's
// built-in font has Latin-1 only. Debian's fonts-dejavu-core; the built-in font without it.
void loadFont(ImGuiIO& io, float scale) {
    const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
    if (std::filesystem::exists(kFont)) {
        static const ImWchar kRanges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2000, 0x206F, 0x2190, 0x22FF, 0};
        if (io.Fonts->AddFontFromFileTTF(kFont, 15.f * scale, nullptr, kRanges)) return;
    }
    ImFontConfig font;
    font.SizePixels = 13.f * scale;
    io.Fonts->AddFontDefault(&font);
}

const char* applyText(ParamApply a) {
    switch (a) {
        case ParamApply::Live:
            return "live";
        case ParamApply::OnReset:
            return "reset";
        case ParamApply::View:
            return "view";
        case ParamApply::Hidden:
            break;
    }
    return "";
}

// A parameter of the method not in use (boundary.<method>.*) stays off the panel.
bool otherMethods(const ParamInfo& p, BoundaryMethod active) {
    if (p.key.rfind("boundary.", 0) != 0) return false;
    const std::string rest = p.key.substr(9);
    const size_t dot = rest.find('.');
    return dot != std::string::npos && rest.substr(0, dot) != enumName(active);
}

// The widget of one table entry over its JSON value. Returns the new value when the user changed
// it; `continuous` says whether it is a drag (a value per frame) rather than a single choice.
std::optional<Json> widget(const ParamInfo& p, const Json& value, const std::string& id, bool& continuous) {
    continuous = false;
    const bool finite = std::isfinite(p.minValue) && std::isfinite(p.maxValue);
    switch (p.kind) {
        case ParamKind::Number: {
            double x = value.get<double>();
            if (finite && p.maxValue - p.minValue <= 1e4) {
                continuous = true;
                // An exclusive lower end is approached, never reached (the table rejects it).
                const double lo = p.minExclusive ? p.minValue + 1e-6 * (p.maxValue - p.minValue) : p.minValue;
                if (ImGui::SliderScalar(id.c_str(), ImGuiDataType_Double, &x, &lo, &p.maxValue, "%.4g",
                                        ImGuiSliderFlags_AlwaysClamp))
                    return Json(x);
            } else if (ImGui::InputDouble(id.c_str(), &x, 0, 0, "%.6g",
                                          ImGuiInputTextFlags_EnterReturnsTrue)) {
                return Json(x);
            }
            return std::nullopt;
        }
        case ParamKind::Integer: {
            int x = value.get<int>();
            if (finite && p.maxValue - p.minValue <= 1000) {
                continuous = true;
                if (ImGui::SliderInt(id.c_str(), &x, int(p.minValue), int(p.maxValue), "%d",
                                     ImGuiSliderFlags_AlwaysClamp))
                    return Json(x);
            } else if (ImGui::InputInt(id.c_str(), &x, 1, 10, ImGuiInputTextFlags_EnterReturnsTrue)) {
                return Json(x);
            }
            return std::nullopt;
        }
        case ParamKind::Boolean: {
            bool b = value.get<bool>();
            if (ImGui::Checkbox(id.c_str(), &b)) return Json(b);
            return std::nullopt;
        }
        case ParamKind::Choice: {
            const std::string current = value.is_string() ? value.get<std::string>() : "";
            std::optional<Json> picked;
            if (ImGui::BeginCombo(id.c_str(), current.c_str())) {
                for (const std::string& c : p.choices)
                    if (ImGui::Selectable(c.c_str(), c == current) && c != current) picked = Json(c);
                ImGui::EndCombo();
            }
            return picked;
        }
        case ParamKind::NumberOrAuto: {
            const std::string& word = p.choices.empty() ? std::string("auto") : p.choices.front();
            bool automatic = value.is_string();
            if (ImGui::Checkbox((word + id).c_str(), &automatic))
                return automatic ? Json(word) : Json(std::clamp(0.0, p.minValue, p.maxValue));
            if (automatic) return std::nullopt;
            ImGui::SameLine();
            double x = value.get<double>();
            if (ImGui::InputDouble(id.c_str(), &x, 0, 0, "%.6g", ImGuiInputTextFlags_EnterReturnsTrue))
                return Json(x);
            return std::nullopt;
        }
        case ParamKind::Vector3: {
            float v[3] = {value[0].get<float>(), value[1].get<float>(), value[2].get<float>()};
            continuous = true;
            if (ImGui::DragFloat3(id.c_str(), v, 0.01f, 0, 0, "%.3g")) return Json::array({v[0], v[1], v[2]});
            return std::nullopt;
        }
        case ParamKind::Text:
        case ParamKind::ChoiceList:
            break;  // names and face lists are the scene file's
    }
    return std::nullopt;
}

}  // namespace

Panel::Panel(float scale) : m_scale(scale) {
    IMGUI_CHECKVERSION();
    ImGuiContext* previous = ImGui::GetCurrentContext();
    m_context = ImGui::CreateContext();
    ImGui::SetCurrentContext(m_context);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.LogFilename = nullptr;
    io.ConfigFlags |= ImGuiConfigFlags_NavEnableKeyboard;
    for (int k = 0; k < ImGuiKey_COUNT; ++k) io.KeyMap[k] = k;  // PanelKey follows ImGuiKey_
    loadFont(io, scale);
    ImGui::StyleColorsDark();
    ImGui::GetStyle().ScaleAllSizes(scale);
    const bool ok = ImGui_ImplOpenGL3_Init("#version 430 core");
    if (!ok) {
        ImGui::DestroyContext(m_context);
        ImGui::SetCurrentContext(previous);
        throw Error("ImGui: the OpenGL3 backend failed");
    }
}

Panel::~Panel() {
    ImGui::SetCurrentContext(m_context);
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext(m_context);
}

void Panel::input(const InputEvent& e) { m_queue.push_back(e); }

float Panel::width() const { return m_panelWidth; }

// ImGui 1.86 reads the input as a state per frame: a press and a release in the same frame would
// be lost. A button or key transition gets a frame of its own, after the events before it, so a
// scripted click (move, press, release) takes three frames as a real one does, and a drag's moves
// are seen with the button down.
void Panel::feedInput() {
    ImGuiIO& io = ImGui::GetIO();
    bool applied = false;
    while (!m_queue.empty()) {
        const InputEvent e = m_queue.front();
        const bool transition = e.type == InputEvent::Type::MouseDown ||
                                e.type == InputEvent::Type::MouseUp || e.type == InputEvent::Type::KeyDown ||
                                e.type == InputEvent::Type::KeyUp;
        if (transition && applied) break;  // the frame sees the moves before it, then the press
        m_queue.pop_front();
        applied = true;
        switch (e.type) {
            case InputEvent::Type::MouseMove:
                io.MousePos = ImVec2(e.x, e.y);
                break;
            case InputEvent::Type::MouseDown:
            case InputEvent::Type::MouseUp:
                io.MousePos = ImVec2(e.x, e.y);
                if (e.button >= 0 && e.button < 3)
                    io.MouseDown[e.button] = e.type == InputEvent::Type::MouseDown;
                break;
            case InputEvent::Type::Wheel:
                io.MouseWheel += e.wheel;
                break;
            case InputEvent::Type::KeyDown:
            case InputEvent::Type::KeyUp: {
                const bool down = e.type == InputEvent::Type::KeyDown;
                if (e.key == PanelKey::Ctrl)
                    io.KeyCtrl = down;
                else if (e.key == PanelKey::Shift)
                    io.KeyShift = down;
                else if (e.key == PanelKey::Alt)
                    io.KeyAlt = down;
                else if (e.key != PanelKey::Count)
                    io.KeysDown[int(e.key)] = down;
                break;
            }
            case InputEvent::Type::Char:
                if (e.codepoint > 0 && e.codepoint < 0x110000) io.AddInputCharacter(e.codepoint);
                break;
        }
        if (transition) break;
    }
}

// Orbit (left drag), pan (right or middle drag) and zoom (wheel) where the panel is not.
void Panel::cameraGestures(ViewSettings& view, int height, PanelActions& actions) {
    ImGuiIO& io = ImGui::GetIO();
    for (int b = 0; b < 3; ++b)
        if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && m_dragButton < 0) m_dragButton = b;
    CameraDesc& c = view.camera;
    if (m_dragButton == 0 && view.dragHand) {
        // Hand mode: the left drag is the hand's, the camera stays.
        if (ImGui::IsMouseDown(0)) {
            actions.handCursor = std::make_pair(io.MousePos.x, io.MousePos.y);
        } else {
            actions.handReleased = true;
            m_dragButton = -1;
        }
    } else if (m_dragButton >= 0) {
        if (!ImGui::IsMouseDown(m_dragButton)) {
            m_dragButton = -1;
        } else {
            const float dx = io.MouseDelta.x, dy = io.MouseDelta.y;
            if (std::isfinite(dx) && std::isfinite(dy) && (dx != 0 || dy != 0)) {
                if (m_dragButton == 0) {
                    c.azimuth = std::remainder(c.azimuth - 0.3f * dx, 360.f);
                    c.elevation = std::clamp(c.elevation + 0.3f * dy, -89.f, 89.f);
                } else {
                    // A pixel at the target's depth, in metres.
                    const float az = c.azimuth * kPi / 180, el = c.elevation * kPi / 180;
                    const float perPixel =
                        2 * c.distance * std::tan(0.5f * c.fov * kPi / 180) / float(height);
                    const Vec3 right{-std::sin(az), std::cos(az), 0};
                    const Vec3 up{-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el)};
                    c.target = c.target - right * (dx * perPixel) + up * (dy * perPixel);
                }
            }
        }
    }
    if (!io.WantCaptureMouse && io.MouseWheel != 0)
        c.distance = std::clamp(c.distance * std::pow(0.9f, io.MouseWheel), 1e-3f, 1e3f);
}

void Panel::remember(const std::string& name, bool valueOnly) {
    if (!ImGui::IsItemVisible()) return;  // scrolled out of the panel: not clickable now
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    // A value widget's item includes its label; a click at a fraction of a slider means the frame.
    const float x1 = valueOnly ? std::min(b.x, a.x + ImGui::CalcItemWidth()) : b.x;
    m_widgets[name] = WidgetRect{a.x, a.y, x1, b.y};
}

PanelActions Panel::frame(int width, int height, float seconds, const PanelStatus& status,
                          ViewSettings& view) {
    ImGui::SetCurrentContext(m_context);
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(width), float(height));
    io.DisplayFramebufferScale = ImVec2(1.f, 1.f);
    io.DeltaTime = seconds > 0 ? seconds : 1.f / 60.f;
    if (status.scene && status.generation != m_generation) {
        m_edit = *status.scene;
        m_generation = status.generation;
        if (m_pathText.empty()) m_pathText = status.scenePath;
    }
    PanelActions actions;
    feedInput();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui::NewFrame();
    m_widgets.clear();
    cameraGestures(view, height, actions);
    if (status.scene) layout(status, view, actions);
    if (m_first) {
        // The first frame sizes the window unseen (ImGui shows an auto-sized window from the
        // second), so that a screenshot of frame one has the panel.
        m_first = false;
        ImGui::EndFrame();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui::NewFrame();
        m_widgets.clear();
        PanelActions none;
        if (status.scene) layout(status, view, none);
    }
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    return actions;
}

void Panel::layout(const PanelStatus& s, ViewSettings& view, PanelActions& actions) {
    const float pad = ImGui::GetStyle().WindowPadding.x;
    ImGui::SetNextWindowPos(ImVec2(pad, pad), ImGuiCond_Always);
    ImGui::SetNextWindowSizeConstraints(ImVec2(340 * m_scale, 0),
                                        ImVec2(420 * m_scale, ImGui::GetIO().DisplaySize.y - 2 * pad));
    ImGui::SetNextWindowBgAlpha(0.85f);
    ImGui::Begin("orilla", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse);
    m_panelWidth = ImGui::GetWindowWidth() + pad;
    ImGui::Text("%s", s.scene->name.c_str());
    ImGui::TextDisabled("t %.3f s  step %ld  %d fluid + %d boundary", s.time, s.step, s.fluidCount,
                        s.boundaryCount);
    ImGui::TextDisabled("%s  |  %.1f frames/s  %.1f steps/s", s.device.c_str(), s.viewFps, s.stepsPerSecond);

    // Play / pause / step / reset. A button's press sets its action; its rectangle is remembered
    // for scripted input.
    auto button = [&](const char* label, bool& pressed) {
        if (ImGui::Button(label)) pressed = true;
        remember(label);
    };
    if (s.playing) button("Pause", actions.pause);
    else button("Play", actions.play);
    ImGui::SameLine();
    button("Step", actions.step);
    ImGui::SameLine();
    button("Reset", actions.reset);
    ImGui::SameLine();
    button("Screenshot", actions.screenshot);
    ImGui::SameLine();
    button(s.recording ? "Stop recording" : "Record", actions.toggleRecording);
    if (s.hasHand) {
        ImGui::Checkbox("Hand: the left drag moves it", &view.dragHand);
        remember("Hand");
    }
    if (s.recording) ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "recording: %ld frames", s.recordedFrames);
    if (!s.message.empty()) ImGui::TextWrapped("%s", s.message.c_str());
    if (!m_error.empty()) ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "%s", m_error.c_str());

    // The scene picker: the presets, or any path.
    if (ImGui::CollapsingHeader("Scene")) {
        remember("Scene");
        if (ImGui::BeginCombo("Preset", std::filesystem::path(s.scenePath).stem().c_str())) {
            for (const std::string& p : s.presets) {
                if (ImGui::Selectable(std::filesystem::path(p).stem().c_str(), p == s.scenePath)) {
                    actions.loadScene = p;
                    m_pathText = p;
                }
            }
            ImGui::EndCombo();
        }
        remember("Preset");
        char buf[1024];
        std::snprintf(buf, sizeof(buf), "%s", m_pathText.c_str());
        if (ImGui::InputText("Path", buf, sizeof(buf))) m_pathText = buf;
        remember("Path");
        ImGui::SameLine();
        if (ImGui::Button("Load")) actions.loadScene = m_pathText;
        remember("Load");
    } else {
        remember("Scene");
    }

    // Live plots of the last steps.
    if (!s.msStep.empty()) {
        char text[64];
        const ImVec2 size(0, 42 * m_scale);
        std::snprintf(text, sizeof(text), "max density error %.2f %%", 100 * s.densityErrorMax.back());
        ImGui::PlotLines("##density", s.densityErrorMax.data(), int(s.densityErrorMax.size()), 0, text, 0.f,
                         FLT_MAX, size);
        std::snprintf(text, sizeof(text), "solver iterations %.0f", s.iterations.back());
        ImGui::PlotLines("##iterations", s.iterations.data(), int(s.iterations.size()), 0, text, 0.f, FLT_MAX,
                         size);
        std::snprintf(text, sizeof(text), "%.1f ms/step", s.msStep.back());
        ImGui::PlotLines("##ms", s.msStep.data(), int(s.msStep.size()), 0, text, 0.f, FLT_MAX, size);
    }
    parameters(view, actions);
    ImGui::End();
}

void Panel::parameters(ViewSettings& view, PanelActions& actions) {
    // The View entries (camera, look, colour field) edit a copy that carries the view's values.
    SceneDesc viewScene = m_edit;
    viewScene.camera = view.camera;
    viewScene.render = view.render;
    viewScene.output.color = view.field;
    std::string group;
    bool open = false;
    ImGui::PushItemWidth(150 * m_scale);
    for (const ParamInfo& p : sceneParamTable().entries) {
        if (p.apply == ParamApply::Hidden || p.kind == ParamKind::Text || p.kind == ParamKind::ChoiceList ||
            otherMethods(p, m_edit.boundary.method))
            continue;
        if (p.group != group) {
            group = p.group;
            // The ones a user touches first start open: the solver, the active method, the view.
            const bool first =
                group == "Solver" || group == "Output" || group.rfind(std::string("Boundary: "), 0) == 0;
            ImGui::SetNextItemOpen(first, ImGuiCond_Once);
            const std::string title = group == "Output" ? "Colour" : group;  // its one shown entry
            open = ImGui::CollapsingHeader(title.c_str());
            remember(title);
            if (open && group == "Output") {
                // The range is the view's, not a scene parameter.
                ImGui::DragFloatRange2("Range", &view.rangeMin, &view.rangeMax,
                                       0.005f * std::max(1e-6f, std::fabs(view.rangeMax - view.rangeMin)), 0,
                                       0, "%.4g", "%.4g");
                remember("Range");
            }
        }
        if (!open) continue;
        SceneDesc& target = p.apply == ParamApply::View ? viewScene : m_edit;
        const std::string label = p.label + (p.unit.empty() ? "" : " [" + p.unit + "]");
        bool continuous = false;
        const std::optional<Json> changed = widget(p, p.get(&target), label + "##" + p.key, continuous);
        const bool released = ImGui::IsItemDeactivatedAfterEdit();
        remember(p.key, p.kind != ParamKind::Boolean);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("%s\n%s%s  (%s)", p.key.c_str(), p.help.c_str(),
                              p.kind == ParamKind::Number || p.kind == ParamKind::Integer
                                  ? ("\nrange " + p.rangeText()).c_str()
                                  : "",
                              p.apply == ParamApply::Live      ? "applied live"
                              : p.apply == ParamApply::OnReset ? "restarts the simulation"
                                                               : "the view only");
        ImGui::SameLine();
        ImGui::TextDisabled("%s", applyText(p.apply));
        if (changed) {
            try {
                p.assign(&target, *changed, "panel: " + p.key);
                m_error.clear();
            } catch (const Error& e) {
                m_error = e.what();
                continue;
            }
            if (p.apply == ParamApply::Live) actions.live = m_edit;
            if (p.apply == ParamApply::View && p.key == "output.color") actions.fieldChanged = true;
        }
        // An on-reset value restarts once, when the drag ends (not on every frame of it).
        if (p.apply == ParamApply::OnReset && ((changed && !continuous) || released))
            actions.restart = m_edit;
    }
    ImGui::PopItemWidth();
    view.camera = viewScene.camera;
    view.render = viewScene.render;
    view.field = viewScene.output.color;
}

#else

bool Panel::available() { return false; }
Panel::Panel(float) { throw Error("built without Dear ImGui (libimgui-dev): no interactive panel"); }
Panel::~Panel() = default;
void Panel::input(const InputEvent&) {}
float Panel::width() const { return 0; }
PanelActions Panel::frame(int, int, float, const PanelStatus&, ViewSettings&) { return {}; }

#endif

}  // namespace orilla::render
