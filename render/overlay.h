// The Dear ImGui overlay drawn into the frames (--overlay): a panel of rows (time, step, particles,
// ms/step, density error, boundary method and its parameters). Headless: a ~20-line platform shim
// (DisplaySize, DeltaTime, no input) against Debian's ImGui 1.86 plus the stock OpenGL3 renderer
// backend, which saves and restores the GL state it touches. Draws into the bound framebuffer.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace orilla::render {

using OverlayRows = std::vector<std::pair<std::string, std::string>>;

class Overlay {
public:
    static bool available();  // built with ImGui
    explicit Overlay(int textScale);  // throws Error when not built with ImGui
    ~Overlay();
    Overlay(const Overlay&) = delete;
    Overlay& operator=(const Overlay&) = delete;

    void draw(int width, int height, float frameSeconds, const std::string& title,
              const OverlayRows& rows);

private:
    bool m_first = true;
};

}  // namespace orilla::render
