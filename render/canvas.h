// Drawing on an Image on the CPU: rectangles, lines, text (stb_easy_font's glyphs, scaled by an
// integer) and image copies. For what is composed after the GL pass — the panels of
// `orilla compare`, the plots of its report — and must look the same on every machine: no GL,
// no fonts from the system, bit-identical output for the same input.
#pragma once

#include <cstdint>
#include <string>

#include "render/image.h"

namespace orilla::render {

struct Rgb {
    uint8_t r = 0, g = 0, b = 0;
};

Image blankImage(int width, int height, Rgb color);
// Pixels [x0, x1) x [y0, y1), clipped; alpha < 1 blends over what is there.
void fillRect(Image& img, int x0, int y0, int x1, int y1, Rgb color, float alpha = 1.f);
void strokeRect(Image& img, int x0, int y0, int x1, int y1, Rgb color, int thickness);
// A line of `thickness` pixels from (x0, y0) to (x1, y1); dash > 0 draws dashes of that length.
void drawLine(Image& img, float x0, float y0, float x1, float y1, Rgb color, int thickness,
              float dash = 0.f);
// Text with its top-left corner at (x, y); glyphs are about 7 * scale pixels tall.
void drawText(Image& img, const std::string& text, int x, int y, int scale, Rgb color);
int textWidth(const std::string& text, int scale);
// Text with a dark one-step shadow, readable on any background.
void drawLabel(Image& img, const std::string& text, int x, int y, int scale, Rgb color = Rgb{242, 242, 242});
// src copied with its top-left corner at (x, y), clipped.
void blit(Image& dst, const Image& src, int x, int y);
// The block [x0, x1) x [y0, y1) of src, clipped.
Image crop(const Image& src, int x0, int y0, int x1, int y1);

}  // namespace orilla::render
