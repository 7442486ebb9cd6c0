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

// A pixel rectangle of the frame the panel should not cover (the tank on screen); empty: none.
struct ScreenRect {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

class Overlay {
public:
    static bool available();  // built with ImGui
    // The font is 13 px times textScale (fractional: it scales with the frame).
    explicit Overlay(float textScale);  // throws Error when not built with ImGui
    ~Overlay();
    Overlay(const Overlay&) = delete;
    Overlay& operator=(const Overlay&) = delete;

    // The panel goes into the largest margin beside `keep` (left, top or bottom), shrunk to fit it
    // (at most to half its size: beyond that it covers rather than becomes unreadable).
    void draw(int width, int height, float frameSeconds, const std::string& title, const OverlayRows& rows,
              const ScreenRect& keep = ScreenRect());
};

}  // namespace orilla::render
