#include "render/overlay.h"

#include <algorithm>

#include "sim/core/error.h"

#if defined(ORILLA_WITH_IMGUI)
#include <imgui.h>
#include <imgui_impl_opengl3.h>
#endif

namespace orilla::render {

#if defined(ORILLA_WITH_IMGUI)

bool Overlay::available() { return true; }

namespace {
// Lays the panel out at `pos` and returns its size.
ImVec2 layout(const std::string& title, const OverlayRows& rows, ImVec2 pos) {
    ImGui::SetNextWindowPos(pos);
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
    const ImVec2 size = ImGui::GetWindowSize();
    ImGui::End();
    return size;
}
}  // namespace

Overlay::Overlay(float textScale) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini beside the frames
    io.LogFilename = nullptr;
    ImFontConfig font;
    font.SizePixels = 13.f * textScale;
    io.Fonts->AddFontDefault(&font);
    ImGui::StyleColorsDark();
    ImGui::GetStyle().ScaleAllSizes(textScale);
    if (!ImGui_ImplOpenGL3_Init("#version 430 core")) throw Error("ImGui: the OpenGL3 backend failed");
}

Overlay::~Overlay() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext();
}

void Overlay::draw(int width, int height, float frameSeconds, const std::string& title,
                   const OverlayRows& rows, const ScreenRect& keep) {
    // The platform shim: a display of the frame's size, the simulated frame time, no input.
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(width), float(height));
    io.DisplayFramebufferScale = ImVec2(1.f, 1.f);
    io.DeltaTime = frameSeconds > 0 ? frameSeconds : 1.f / 30.f;
    // A first pass lays the panel out unseen at full size (ImGui also sizes an auto-resizing
    // window during its first frame and shows it from the second: a headless overlay has no second
    // chance); the second draws it into the margin beside `keep` that fits it best.
    const float pad = ImGui::GetStyle().WindowPadding.x;
    io.FontGlobalScale = 1.f;
    ImGui_ImplOpenGL3_NewFrame();
    ImGui::NewFrame();
    const ImVec2 full = layout(title, rows, ImVec2(pad, pad));
    ImGui::EndFrame();
    struct Margin {
        float x, y, w, h;
    };
    const float W = float(width), H = float(height);
    const bool kept = keep.x1 > keep.x0 && keep.y1 > keep.y0;
    const Margin margins[] = {{0, 0, kept ? keep.x0 : W, H},                        // left
                              {0, 0, W, kept ? keep.y0 : H},                        // top
                              {0, kept ? keep.y1 : 0, W, kept ? H - keep.y1 : H}};  // bottom
    float scale = 0;
    Margin best = margins[0];
    for (const Margin& m : margins) {
        const float s = std::min({1.f, (m.w - 2 * pad) / full.x, (m.h - 2 * pad) / full.y});
        if (s > scale) scale = s, best = m;
    }
    scale = std::max(scale, 0.5f);
    const bool bottom = best.y > 0;
    const ImVec2 pos(best.x + pad, bottom ? H - pad - full.y * scale : best.y + pad);
    io.FontGlobalScale = scale;
    // An auto-resizing window takes its size from the previous frame's contents: one more unseen
    // pass at this scale, then the one drawn.
    for (int pass = 0; pass < 2; ++pass) {
        ImGui_ImplOpenGL3_NewFrame();
        ImGui::NewFrame();
        layout(title, rows, pos);
        if (pass == 0) ImGui::EndFrame();
    }
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

#else

bool Overlay::available() { return false; }
Overlay::Overlay(float) { throw Error("built without Dear ImGui (libimgui-dev)"); }
Overlay::~Overlay() = default;
void Overlay::draw(int, int, float, const std::string&, const OverlayRows&, const ScreenRect&) {}

#endif

}  // namespace orilla::render
