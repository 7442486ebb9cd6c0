#include "render/overlay.h"

#include "sim/core/error.h"

#if defined(ORILLA_WITH_IMGUI)
#include <imgui.h>
#include <imgui_impl_opengl3.h>
#endif

namespace orilla::render {

#if defined(ORILLA_WITH_IMGUI)

bool Overlay::available() { return true; }

namespace {
void layout(const std::string& title, const OverlayRows& rows) {
    const float pad = ImGui::GetStyle().WindowPadding.x;
    ImGui::SetNextWindowPos(ImVec2(pad, pad));
    ImGui::SetNextWindowBgAlpha(0.6f);
    ImGui::Begin(title.c_str(), nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                     ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_NoSavedSettings);
    ImGui::TextUnformatted(title.c_str());
    ImGui::Separator();
    if (ImGui::BeginTable("rows", 2)) {
        for (const auto& [key, value] : rows) {
            ImGui::TableNextRow();
            ImGui::TableSetColumnIndex(0);
            ImGui::TextDisabled("%s", key.c_str());
            ImGui::TableSetColumnIndex(1);
            ImGui::TextUnformatted(value.c_str());
        }
        ImGui::EndTable();
    }
    ImGui::End();
}
}  // namespace

Overlay::Overlay(int textScale) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini beside the frames
    io.LogFilename = nullptr;
    ImFontConfig font;
    font.SizePixels = 13.f * textScale;
    io.Fonts->AddFontDefault(&font);
    ImGui::StyleColorsDark();
    ImGui::GetStyle().ScaleAllSizes(float(textScale));
    if (!ImGui_ImplOpenGL3_Init("#version 430 core")) throw Error("ImGui: the OpenGL3 backend failed");
}

Overlay::~Overlay() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext();
}

void Overlay::draw(int width, int height, float frameSeconds, const std::string& title,
                   const OverlayRows& rows) {
    // The platform shim: a display of the frame's size, the simulated frame time, no input.
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(width), float(height));
    io.DisplayFramebufferScale = ImVec2(1.f, 1.f);
    io.DeltaTime = frameSeconds > 0 ? frameSeconds : 1.f / 30.f;
    // ImGui sizes an auto-resizing window during its first frame and shows it from the second:
    // a headless overlay has no second chance, so the first call lays out one frame unseen.
    for (int pass = m_first ? 0 : 1; pass < 2; ++pass) {
        ImGui_ImplOpenGL3_NewFrame();
        ImGui::NewFrame();
        layout(title, rows);
        if (pass == 0) ImGui::EndFrame();
    }
    m_first = false;
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

#else

bool Overlay::available() { return false; }
Overlay::Overlay(int) { throw Error("built without Dear ImGui (libimgui-dev)"); }
Overlay::~Overlay() = default;
void Overlay::draw(int, int, float, const std::string&, const OverlayRows&) {}

#endif

}  // namespace orilla::render
