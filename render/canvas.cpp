#include "render/canvas.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <stb/stb_easy_font.h>

namespace orilla::render {

Image blankImage(int width, int height, Rgb c) {
    Image img;
    img.width = width;
    img.height = height;
    img.rgba.resize(size_t(width) * height * 4);
    for (size_t i = 0; i < img.rgba.size(); i += 4) {
        img.rgba[i] = c.r;
        img.rgba[i + 1] = c.g;
        img.rgba[i + 2] = c.b;
        img.rgba[i + 3] = 255;
    }
    return img;
}

void fillRect(Image& img, int x0, int y0, int x1, int y1, Rgb c, float alpha) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0);
    x1 = std::min(x1, img.width), y1 = std::min(y1, img.height);
    const float a = std::clamp(alpha, 0.f, 1.f);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            uint8_t* p = img.pixel(x, y);
            if (a >= 1.f) {
                p[0] = c.r, p[1] = c.g, p[2] = c.b;
            } else {
                p[0] = uint8_t(std::lround(p[0] + a * (c.r - p[0])));
                p[1] = uint8_t(std::lround(p[1] + a * (c.g - p[1])));
                p[2] = uint8_t(std::lround(p[2] + a * (c.b - p[2])));
            }
            p[3] = 255;
        }
}

void strokeRect(Image& img, int x0, int y0, int x1, int y1, Rgb c, int t) {
    fillRect(img, x0, y0, x1, y0 + t, c);
    fillRect(img, x0, y1 - t, x1, y1, c);
    fillRect(img, x0, y0, x0 + t, y1, c);
    fillRect(img, x1 - t, y0, x1, y1, c);
}

void drawLine(Image& img, float x0, float y0, float x1, float y1, Rgb c, int thickness, float dash) {
    const float dx = x1 - x0, dy = y1 - y0, len = std::sqrt(dx * dx + dy * dy);
    const int steps = std::max(1, int(std::ceil(len * 2.f)));  // half-pixel steps
    const int lo = -(thickness - 1) / 2, hi = thickness / 2;
    for (int s = 0; s <= steps; ++s) {
        const float t = float(s) / steps;
        if (dash > 0.f && int(std::floor(t * len / dash)) % 2 == 1) continue;
        const int x = int(std::lround(x0 + t * dx)), y = int(std::lround(y0 + t * dy));
        fillRect(img, x + lo, y + lo, x + hi + 1, y + hi + 1, c);
    }
}

void drawText(Image& img, const std::string& text, int x, int y, int scale, Rgb c) {
    std::vector<char> buffer(text.size() * 270 + 1024);  // stb: at most ~270 bytes per glyph
    const int quads = stb_easy_font_print(0, 0, const_cast<char*>(text.c_str()), nullptr,
                                          buffer.data(), int(buffer.size()));
    struct V { float x, y, z; unsigned char c[4]; };
    const V* v = reinterpret_cast<const V*>(buffer.data());
    for (int q = 0; q < quads; ++q) {
        const V* k = v + 4 * q;  // an axis-aligned quad: corners 0 and 2 are opposite
        const int qx0 = int(std::lround(std::min(k[0].x, k[2].x) * scale)) + x;
        const int qx1 = int(std::lround(std::max(k[0].x, k[2].x) * scale)) + x;
        const int qy0 = int(std::lround(std::min(k[0].y, k[2].y) * scale)) + y;
        const int qy1 = int(std::lround(std::max(k[0].y, k[2].y) * scale)) + y;
        fillRect(img, qx0, qy0, qx1, qy1, c);
    }
}

int textWidth(const std::string& text, int scale) {
    return stb_easy_font_width(const_cast<char*>(text.c_str())) * scale;
}

void drawLabel(Image& img, const std::string& text, int x, int y, int scale, Rgb c) {
    drawText(img, text, x + scale, y + scale, scale, Rgb{0, 0, 0});
    drawText(img, text, x, y, scale, c);
}

void blit(Image& dst, const Image& src, int x, int y) {
    for (int sy = 0; sy < src.height; ++sy) {
        const int dy = y + sy;
        if (dy < 0 || dy >= dst.height) continue;
        for (int sx = 0; sx < src.width; ++sx) {
            const int dx = x + sx;
            if (dx < 0 || dx >= dst.width) continue;
            const uint8_t* s = src.pixel(sx, sy);
            uint8_t* d = dst.pixel(dx, dy);
            d[0] = s[0], d[1] = s[1], d[2] = s[2], d[3] = 255;
        }
    }
}

Image crop(const Image& src, int x0, int y0, int x1, int y1) {
    x0 = std::clamp(x0, 0, src.width), x1 = std::clamp(x1, x0, src.width);
    y0 = std::clamp(y0, 0, src.height), y1 = std::clamp(y1, y0, src.height);
    Image out = blankImage(x1 - x0, y1 - y0, Rgb{});
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const uint8_t* s = src.pixel(x, y);
            uint8_t* d = out.pixel(x - x0, y - y0);
            d[0] = s[0], d[1] = s[1], d[2] = s[2];
        }
    return out;
}

}  // namespace orilla::render
